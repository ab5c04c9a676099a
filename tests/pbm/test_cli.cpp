// needle-pbm as a user runs it: a good run writes pbm.h5 with the minimum names; each bad
// input gives a message naming the file, the JSON path and what was expected, a non-zero
// exit status and no output file.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/hdf5/H5File.hpp"
#include "support/RunCommand.hpp"

namespace fs = std::filesystem;

namespace {
using Result = needle::test::CommandResult;

Result runPbm(const std::string& args) { return needle::test::runCommand(std::string(NEEDLE_PBM_EXE) + " " + args); }

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("needle-pbm-cli-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

const std::string kKernels = std::string(NEEDLE_SOURCE_DIR) + "/data/kernels/paper-2019.json";

const std::string kRun = R"({
  "grid": {"variable": "aspect_ratio", "spacing": "uniform", "min": 0.9, "max": 20.9, "classes": 40},
  "initial": {"form": "gaussian", "mean": 12.0, "sd": 2.0, "total": 100},
  "operating": {"omega_rpm": 45, "sigma_lid_over_sigma_y": 4.38e-4},
  "output": {"times": {"end": 100, "count": 11}}
})";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

void expectRefused(const std::string& name, const std::string& kernels, const std::string& run,
                   const std::vector<std::string>& message_parts) {
  const fs::path d = scratch(name);
  const fs::path k = d / "kernels.json", r = d / "run.json", out = d / "pbm.h5";
  if (!kernels.empty()) write(k, kernels);
  if (!run.empty()) write(r, run);
  const Result res = runPbm("run -k " + (kernels.empty() ? kKernels : k.string()) + " -c " + r.string() + " -o " + out.string());
  INFO(name << ": " << res.output);
  CHECK(res.status != 0);
  for (const auto& part : message_parts) CHECK_THAT(res.output, Catch::Contains(part));
  CHECK_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(d)) CHECK(e.path().filename().string().find("partial") == std::string::npos);
}
}  // namespace

TEST_CASE("needle-pbm run writes pbm.h5 with the minimum names and units", "[pbm][cli]") {
  const fs::path d = scratch("good");
  write(d / "run.json", kRun);
  const Result res = runPbm("run -k " + kKernels + " -c " + (d / "run.json").string() + " -o " + (d / "pbm.h5").string());
  INFO(res.output);
  REQUIRE(res.status == 0);
  needle::h5::Reader r(d / "pbm.h5");
  for (const char* name : {"/time", "/work", "/classes/pivot", "/classes/edges", "/N", "/moments/M0", "/moments/M1",
                           "/lognormal/time", "/lognormal/a", "/lognormal/b", "/lognormal/a_se", "/lognormal/b_se",
                           "/solver", "/provenance", "/provenance/json"})
    CHECK(r.exists(name));
  CHECK(r.shape("/N") == std::vector<hsize_t>{11, 40});
  CHECK(r.stringAttribute("/time", "units") == "s");
  CHECK(r.stringAttribute("/provenance", "kernels_sha256").size() == 64);
  const auto M1 = r.doubles("/moments/M1");
  CHECK(std::abs(M1.back() / M1.front() - 1.0) < 1e-10);
}

TEST_CASE("needle-pbm validate checks and writes nothing", "[pbm][cli]") {
  const fs::path d = scratch("validate");
  write(d / "run.json", kRun);
  const Result res = runPbm("validate -k " + kKernels + " -c " + (d / "run.json").string());
  CHECK(res.status == 0);
  CHECK_THAT(res.output, Catch::Contains("valid"));
  CHECK_FALSE(fs::exists("run/pbm.h5.partial"));
}

TEST_CASE("needle-pbm refuses bad input clearly and writes nothing", "[pbm][cli]") {
  expectRefused("malformed", "", R"({"grid": {"variable": "aspect_ratio",, }})", {"run.json", "line 1", "not valid JSON"});
  expectRefused("unknown-key", "", replaced(kRun, R"("total": 100)", R"("total": 100, "colour": 3)"),
                {"run.json", "/initial/colour", "unknown key"});
  expectRefused("negative-rate",
                R"({"size_variable": "aspect_ratio", "rate": {"form": "constant", "per": "time", "value": -0.1},
                    "daughters": {"form": "uniform_binary"}})",
                kRun, {"kernels.json", "/rate/value", "must be >= 0"});
  expectRefused("sd-zero", "", replaced(kRun, R"("sd": 2.0)", R"("sd": 0)"), {"run.json", "/initial/sd", "must be > 0"});
  expectRefused("daughter-sd-negative",
                R"({"size_variable": "aspect_ratio", "rate": {"form": "constant", "per": "time", "value": 0.1},
                    "daughters": {"form": "gaussian", "mean": 0.5, "sd": -0.1}})",
                kRun, {"kernels.json", "/daughters/sd", "must be > 0"});
  expectRefused("one-class", "", replaced(kRun, R"("classes": 40)", R"("classes": 1)"),
                {"run.json", "/grid/classes", "at least 2 classes"});
  expectRefused("missing-run", "", "", {"run.json", "file not found"});
  {
    const fs::path d = scratch("unreadable");
    fs::create_directories(d / "run.json");  // a folder where a file should be
    const Result res = runPbm("run -k " + kKernels + " -c " + (d / "run.json").string() + " -o " + (d / "pbm.h5").string());
    CHECK(res.status != 0);
    CHECK_THAT(res.output, Catch::Contains("is a directory"));
    CHECK_FALSE(fs::exists(d / "pbm.h5"));
  }
  expectRefused("not-hdf5", "",
                replaced(kRun, R"("form": "gaussian", "mean": 12.0, "sd": 2.0, "total": 100)",
                         R"("form": "hdf5_histogram", "file": "nothere.h5", "dataset": "/N")"),
                {"nothere.h5", "file not found"});
  expectRefused("wrong-variable", "", replaced(kRun, R"("variable": "aspect_ratio")", R"("variable": "length")"),
                {"paper-2019.json", "/size_variable", "aspect_ratio"});
  expectRefused("no-operating", "", replaced(kRun, R"("operating": {"omega_rpm": 45, "sigma_lid_over_sigma_y": 4.38e-4},)", ""),
                {"run.json", "dimensionless work", "operating"});
  expectRefused("negative-power-from-zero-work",
                R"({"size_variable": "aspect_ratio", "rate": {"form": "work_power_exp", "A": 5.2, "p": -0.31, "c": -0.035},
                    "daughters": {"form": "gaussian", "mean": 0.5, "sd": 0.16}})",
                kRun, {"run.json", "infinite at W = 0", "work_at_start"});
}
