// JSON input errors name the file, the JSON path and what was expected.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "common/json/JsonInput.hpp"

using needle::InputError;
using needle::JsonInput;

TEST_CASE("JsonInput names the path and the expectation", "[common][json]") {
  const nlohmann::json j = nlohmann::json::parse(R"({"particles": {"aspect_ratio": {"sd": -1, "mean": "x"}, "list": [1, 2, "a"]}})");
  const JsonInput root(j, "scene.json", "");
  const JsonInput ar = root.at("particles").at("aspect_ratio");
  CHECK_THROWS_WITH(ar.at("sd").positive(), "scene.json: /particles/aspect_ratio/sd: must be > 0, got -1");
  CHECK_THROWS_WITH(ar.at("mean").number(), "scene.json: /particles/aspect_ratio/mean: must be a number, got a string");
  CHECK_THROWS_WITH(ar.at("median"), "scene.json: /particles/aspect_ratio/median: required key is missing");
  CHECK_THROWS_WITH(root.at("particles").at("list").numbers(), "scene.json: /particles/list/2: must be a number, got a string");
  CHECK_THROWS_WITH(ar.allowOnly({"sd"}), Catch::StartsWith("scene.json: /particles/aspect_ratio/mean: unknown key"));
  CHECK_NOTHROW(ar.allowOnly({"sd", "mean"}));
  CHECK_THROWS_WITH(JsonInput(nlohmann::json("rpm"), "s.json", "/unit").oneOf({"rad/s"}),
                    "s.json: /unit: must be one of \"rad/s\", got \"rpm\"");
}

TEST_CASE("JsonInput::parseFile reports missing files and syntax errors with line and column", "[common][json]") {
  const auto dir = std::filesystem::temp_directory_path() / "needle-json-test";
  std::filesystem::create_directories(dir);
  const auto bad = dir / "bad.json";
  std::ofstream(bad) << "{\n  \"a\": 1,\n  \"b\": ]\n}\n";
  CHECK_THROWS_WITH(JsonInput::parseFile(bad), Catch::Contains("bad.json: line 3, column 8: not valid JSON"));
  CHECK_THROWS_WITH(JsonInput::parseFile(dir / "none.json"), Catch::EndsWith("none.json: file not found"));
  CHECK_THROWS_AS(JsonInput::parseFile(dir), InputError);
}
