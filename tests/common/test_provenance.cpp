// SHA-256 against the FIPS 180-2 test vectors; provenance records canonical input and its hash.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "common/provenance/Provenance.hpp"
#include "common/provenance/Sha256.hpp"

using namespace needle;

TEST_CASE("SHA-256 test vectors", "[common][provenance]") {
  CHECK(sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST_CASE("canonical JSON does not depend on key order or spacing", "[common][provenance]") {
  const auto a = nlohmann::json::parse(R"({"b": 1, "a": [1, 2]})");
  const auto b = nlohmann::json::parse("{\"a\":[1,2],\n \"b\":1}");
  CHECK(Provenance::canonical(a) == Provenance::canonical(b));
  const auto p = std::filesystem::temp_directory_path() / "needle-prov.json";
  std::ofstream(p) << a.dump();
  const char* argv[] = {"needle-test", "run", "with space"};
  Provenance prov("needle-test", 3, argv);
  prov.addJsonInput("scene", p, a);
  const auto j = prov.toJson();
  CHECK(j["command_line"] == "needle-test run 'with space'");
  CHECK(j["inputs"][0]["canonical_sha256"] == sha256Hex(R"({"a":[1,2],"b":1})"));
  CHECK(j["code_version"].get<std::string>().size() > 0);
}
