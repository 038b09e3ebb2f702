// `thermoform calibrate` as a user runs it, on measurements the simulator made at known
// parameters: recovery (the fitted simulation matches the data, the mold offset is found),
// resume after a kill, a state folder of another command refused, bad measurements refused.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "calibration_fixture.hpp"
#include "tf/host/calibration/ranks.hpp"

namespace fs = std::filesystem;
using namespace tf::host::test;

namespace {

// Narrowed ranges around the truth (the test must finish in about a minute on 2 cores).
std::string narrow_ranges(const fs::path& dir) {
  return write(dir / "ranges.json", R"({"youngs_modulus_pa": [1.5e6, 4.5e6], "creep_per_s": [200, 800],
                                        "yield_strain": [0.04, 0.1], "viscosity_s": [1e-5, 5e-5]})");
}

tf::sim::Params truth() {
  tf::sim::Params p = calibration_machine();
  p.youngs_modulus_pa = 3.4e6;  // off the grid of every test below
  p.creep_per_s = 430;
  p.yield_strain = 0.083;
  p.viscosity_s = 3.3e-5;
  return p;
}

std::string command(const SyntheticMeasurement& s, const fs::path& dir, const std::string& extra) {
  return "calibrate --mold " + s.mold + " --measured " + s.measured + " --params " + s.params + " --ranges " +
         narrow_ranges(dir) + " --out " + (dir / "PARAMS.json").string() + " " + extra;
}

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

}  // namespace

TEST(CmdCalibrate, RecoversTheSimulatorsOwnDataAndTheMoldOffset) {
  const fs::path d = temp_dir("cmd_calibrate");
  const Eigen::Vector3d offset(0.6, -0.8, 0.0);  // 1 mm
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 300, offset, 0.1);
  const CliRun r = thermoform(command(s, d, "--grid 2 --search-triangles 300 --triangles 300 --refine-evaluations 8 --jobs 2"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rep = read_json(d / "PARAMS_report.json");
  const auto& c = rep["chosen"];
  // 0.1 mm noise per coordinate alone gives a mean distance of 0.1 sqrt(8/pi) = 0.16 mm.
  EXPECT_LT(c["error_mm"].get<double>(), 0.3) << rep.dump(1);
  const Eigen::Vector3d t(c["translation_mm"][0], c["translation_mm"][1], c["translation_mm"][2]);
  EXPECT_LT((t - offset).norm(), 0.2) << rep.dump(1);
  // PARAMS.json is a parameter file every command reads.
  const CliRun again = thermoform("params --check " + (d / "PARAMS.json").string());
  EXPECT_EQ(again.exit_code, 0) << again.output;
  for (const char* f : {"PARAMS_errors.csv", "PARAMS_histogram.png", "PARAMS_error_map.png"}) EXPECT_TRUE(fs::exists(d / f)) << f;
  EXPECT_EQ(lines_of(d / "PARAMS_errors.csv").size(), 1u + rep["simulations_run"].get<size_t>()) << "one line per simulation";
  EXPECT_NE(r.output.find("grid best:"), std::string::npos);
  EXPECT_NE(r.output.find("local search best:"), std::string::npos);
  std::printf("recovery: %s\n", c.dump().c_str());
}

TEST(CmdCalibrate, ResumesAfterAKillWithTheSameResult) {
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 300, {0.3, 0.2, 0}, 0.1, 6.0);
  const std::string opts =
      "--grid 2 --search-triangles 300 --triangles 300 --refine-evaluations 4 --local-starts 1 --final-candidates 1 --jobs 1";
  // Uninterrupted, in its own folder.
  fs::create_directories(d / "a");
  const CliRun a = thermoform(command(s, d / "a", opts));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  // Killed once a few simulations are recorded, then run again.
  fs::create_directories(d / "b");
  const std::string cmd = std::string(TF_BINARY_DIR) + "/bin/thermoform " + command(s, d / "b", opts);
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const fs::path log = d / "b" / "PARAMS.json.state" / "evaluations.jsonl";
  for (int i = 0; i < 600 && (!fs::exists(log) || lines_of(log).size() < 5); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  // Whole records only: a kill during a write may leave a torn last line, which the rerun drops.
  size_t recorded = 0;
  for (const std::string& l : lines_of(log)) recorded += nlohmann::json::accept(l);
  ASSERT_GE(recorded, 5u);
  ASSERT_LT(recorded, 17u) << "the run finished before the kill: nothing to resume";
  const CliRun b = thermoform(command(s, d / "b", opts));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const auto ra = read_json(d / "a" / "PARAMS_report.json"), rb = read_json(d / "b" / "PARAMS_report.json");
  EXPECT_EQ(rb["simulations_from_state"].get<int>(), static_cast<int>(recorded));
  EXPECT_EQ(ra["chosen"]["parameters"], rb["chosen"]["parameters"]);
  EXPECT_DOUBLE_EQ(ra["best_error_mm"].get<double>(), rb["best_error_mm"].get<double>());
  EXPECT_EQ(read_json(d / "a" / "PARAMS.json"), read_json(d / "b" / "PARAMS.json"));
}

TEST(CmdCalibrate, RefusesTheStateOfAnotherCommand) {
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 300, {0, 0, 0}, 0.0, 8.0);
  const std::string state = " --state " + (d / "st").string();
  const CliRun a = thermoform(command(s, d, "--grid 1 --search-triangles 300 --triangles 300 --refine-evaluations 0" + state));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const CliRun b = thermoform(command(s, d, "--grid 2 --search-triangles 300 --triangles 300 --refine-evaluations 0" + state));
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_NE(b.output.find("belongs to a different calibration command (grid: 1 there, 2 here)"), std::string::npos) << b.output;
  // The same command again resumes: nothing to simulate.
  const CliRun c = thermoform(command(s, d, "--grid 1 --search-triangles 300 --triangles 300 --refine-evaluations 0" + state));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  EXPECT_NE(c.output.find(" 0 simulations run"), std::string::npos) << c.output;
}

TEST(CmdCalibrate, RefusesBadMeasurements) {
  const fs::path d = temp_dir("cmd_calibrate");
  const std::string mold = write(d / "pyramid.obj", calibration_pyramid_obj());
  const std::string machine = write(d / "machine.json", tf::sim::params_to_json_text(calibration_machine()));
  auto run = [&](const std::string& measured_text) {
    const std::string m = write(d / "M.json", measured_text);
    return thermoform("calibrate --mold " + mold + " --params " + machine + " --measured " + m + " --out " +
                      (d / "P.json").string() + " --grid 1 --search-triangles 300 --triangles 300 --state " +
                      (d / ("st" + std::to_string(std::rand()))).string());
  };
  CliRun r = run(R"({"points": []})");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("M.json: \"points\" is empty"), std::string::npos) << r.output;
  r = run(R"({"points": [{"flat_mm": [0, 0], "position_mm": [0, NaN, 0]}]})");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("not valid JSON"), std::string::npos) << r.output;
  // Points of another part: a flat sheet 40 mm above the clamp plane.
  nlohmann::json pts = nlohmann::json::array();
  for (int i = -40; i <= 40; i += 5)
    for (int j = -40; j <= 40; j += 5) pts.push_back({{"flat_mm", {i, j}}, {"position_mm", {i, j, 100}}, {"confidence", 1}});
  r = run(nlohmann::json{{"frame", "mold"}, {"points", pts}}.dump());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("does not belong to this mold"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "P.json"));
}

TEST(CmdCalibrate, TwoMpiRanksGiveTheSingleProcessResult) {
  if (!tf::host::calibration::Ranks::built_with_mpi()) GTEST_SKIP() << "built without MPI (libopenmpi-dev)";
  if (!fs::exists("/usr/bin/mpirun")) GTEST_SKIP() << "no mpirun (openmpi-bin)";
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 300, {0.3, 0.2, 0}, 0.1, 6.0);
  const std::string opts =
      "--grid 2 --search-triangles 300 --triangles 300 --refine-evaluations 4 --local-starts 2 --final-candidates 1 --jobs 1";
  fs::create_directories(d / "one");
  fs::create_directories(d / "mpi");
  const CliRun a = thermoform(command(s, d / "one", opts));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  // As root OpenMPI needs both variables; --oversubscribe in case the machine has one core.
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -np 2 --oversubscribe " +
                          std::string(TF_BINARY_DIR) + "/bin/thermoform " + command(s, d / "mpi", opts) + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << out;
  EXPECT_NE(out.find("on each of 2 MPI ranks"), std::string::npos) << out;
  const auto ra = read_json(d / "one" / "PARAMS_report.json"), rb = read_json(d / "mpi" / "PARAMS_report.json");
  EXPECT_EQ(ra["chosen"]["parameters"], rb["chosen"]["parameters"]);
  EXPECT_EQ(ra["grid_best"]["parameters"], rb["grid_best"]["parameters"]);
  EXPECT_DOUBLE_EQ(ra["best_error_mm"].get<double>(), rb["best_error_mm"].get<double>());
  // The same error for every simulation (the CSV's rows in whatever order they finished).
  auto rows = [](const fs::path& csv) {
    std::vector<std::string> v = lines_of(csv);
    for (auto& l : v) {  // stage, index, the 4 parameters, triangles, the errors and the translation: 12 columns
      size_t k = 0;
      for (int c = 0; c < 12 && k != std::string::npos; ++c) k = l.find(',', k + (c ? 1 : 0));
      l = l.substr(0, k);
    }
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(rows(d / "one" / "PARAMS_errors.csv"), rows(d / "mpi" / "PARAMS_errors.csv"));
}

// The issue's check of the fast search: on a synthetic case, the search on a coarse sheet with
// its final stage at full resolution chooses what the plain search at full resolution throughout
// chooses. "The same" is the same point, or one whose full-resolution error is within the
// command's --same-tolerance-mm (0.01 mm) of the plain choice's: a difference a fifth of what the
// measurement itself resolves (test_measure: 0.049 mm mean 3D error), fixed before this was run.
TEST(CmdCalibrate, FastSearchChoosesWhatThePlainFullResolutionSearchChooses) {
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 2400, {0.6, -0.8, 0}, 0.1);
  // Y and c_yield, the parameters the pyramid determines best, on a 3 x 3 grid; the rest fixed.
  const std::string ranges = write(d / "yc.json", R"({"youngs_modulus_pa": [1.5e6, 4.5e6], "creep_per_s": [430, 430],
                                        "yield_strain": [0.04, 0.1], "viscosity_s": [3.3e-5, 3.3e-5]})");
  auto run = [&](const std::string& name, const std::string& tri) {
    fs::create_directories(d / name);
    const CliRun r = thermoform("calibrate --mold " + s.mold + " --measured " + s.measured + " --params " + s.params +
                                " --ranges " + ranges + " --out " + (d / name / "P.json").string() +
                                " --grid 3 --refine-evaluations 0 --jobs 2" + tri);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return read_json(d / name / "P_report.json");
  };
  const auto plain = run("plain", " --search-triangles 1200 --triangles 1200");
  const auto fast = run("fast", " --search-triangles 600 --triangles 1200");
  const double plain_error = plain["chosen"]["error_mm"].get<double>();
  const double fast_error = fast["chosen"]["error_mm"].get<double>();
  std::printf("plain: %s\nfast:  %s, %zu points at full resolution (discrepancy margin %.4f mm over %d)\n",
              plain["chosen"].dump().c_str(), fast["chosen"].dump().c_str(), fast["final_candidates"].size(),
              fast["final_stage"]["discrepancy_margin_mm"].get<double>(),
              fast["final_stage"]["discrepancy_samples"].get<int>());
  EXPECT_EQ(fast["chosen"]["triangles"], plain["chosen"]["triangles"]);
  if (fast["chosen"]["parameters"] != plain["chosen"]["parameters"]) {
    EXPECT_LE(fast_error, plain_error + 0.01);
  }
  EXPECT_EQ(fast["final_stage"]["left_unchecked_by_final_max"].get<int>(), 0);
  // Fewer full-resolution simulations than the plain search's 9 grid points (+ check and final).
  EXPECT_LT(fast["final_candidates"].size(), 9u);
}

// The early stop abandons losing simulations only: with it and without it the same grid best,
// local-search bests, final candidates and choice.
TEST(CmdCalibrate, EarlyStopNeverChangesTheChoice) {
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), 600, {0.6, -0.8, 0}, 0.1);
  const std::string opts = "--grid 2 --search-triangles 300 --triangles 300 --refine-evaluations 4 --local-starts 2 --jobs 2";
  fs::create_directories(d / "off");
  fs::create_directories(d / "on");
  const CliRun a = thermoform(command(s, d / "off", opts));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const CliRun b = thermoform(command(s, d / "on", opts + " --early-stop"));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  const auto ra = read_json(d / "off" / "PARAMS_report.json"), rb = read_json(d / "on" / "PARAMS_report.json");
  EXPECT_EQ(ra["simulations_stopped_early"].get<int>(), 0);
  EXPECT_GT(rb["simulations_stopped_early"].get<int>(), 0) << "nothing abandoned: the test shows nothing";
  // The same points with the same errors (to round-off: a simulation run twice can differ in the
  // last bits, with Eigen's vectorised sums depending on memory alignment).
  auto same = [](const nlohmann::json& x, const nlohmann::json& y, const std::string& what) {
    EXPECT_EQ(x["parameters"], y["parameters"]) << what;
    EXPECT_EQ(x["completed"], y["completed"]) << what;
    EXPECT_NEAR(x["error_mm"].get<double>(), y["error_mm"].get<double>(), 1e-9) << what;
  };
  for (const char* k : {"grid_best", "local_search_best", "chosen"}) same(ra[k], rb[k], k);
  for (const char* k : {"local_search_bests", "final_candidates"}) {
    ASSERT_EQ(ra[k].size(), rb[k].size()) << k;
    for (size_t i = 0; i < ra[k].size(); ++i) same(ra[k][i], rb[k][i], k + std::to_string(i));
  }
  EXPECT_EQ(read_json(d / "off" / "PARAMS.json"), read_json(d / "on" / "PARAMS.json"));
  std::printf("early stop: %d of %d simulations abandoned, same choice\n", rb["simulations_stopped_early"].get<int>(),
              rb["simulations_run"].get<int>());
}

// Validation as in the paper: parameters calibrated on the pyramid predict another part, a
// hemisphere formed with the same (true) parameters, with an error close to the calibration's.
// The paper's figures (§4, "Quantitative evaluation"): 1.3 mm on the pyramid, then 1.5 and 1.6 mm
// on the hemisphere and the cat with the pyramid's parameters, ratios 1.15 and 1.23; "close" is
// taken as the larger, rounded up: prediction error <= 1.25 x calibration error (fixed before it
// was run on this search).
// At 600 sheet triangles, not the 300 of the other tests: at 300 the pyramid's error has a second
// basin that is an artefact of the coarse sheet (Y 4.5 MPa, c_yield 0.1: 0.172-0.182 mm against
// 0.163 at the truth, and 0.279 there at 1500 triangles), and the search fitted the pyramid there
// to 0.172 mm and missed the hemisphere by 0.312 mm (ratio 1.82); docs/calibration.md, "Validation".
TEST(CmdCalibrate, ParametersFromThePyramidPredictAHemisphere) {
  const std::string tri = " --search-triangles 600 --triangles 600";
  const int kTri = 600;
  const fs::path d = temp_dir("cmd_calibrate");
  const SyntheticMeasurement s = make_synthetic_measurement(d, truth(), kTri, {0.6, -0.8, 0}, 0.1);
  const CliRun r = thermoform(command(s, d, "--grid 2 --refine-evaluations 8 --jobs 2" + tri));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const double calibration_error = read_json(d / "PARAMS_report.json")["best_error_mm"].get<double>();
  const auto found = read_json(d / "PARAMS.json");

  const std::string hemi = (d / "hemisphere.stl").string();
  const CliRun m = thermoform("example-mold hemisphere --radius-mm 25 --segments 32 --rings 8 --out " + hemi);
  ASSERT_EQ(m.exit_code, 0) << m.output;
  const SyntheticMeasurement h = make_synthetic_measurement(d, truth(), kTri, {-0.5, 0.3, 0.2}, 0.1, 4.0, hemi, "HEMI.json");
  // The found parameters as fixed ranges: one simulation of the hemisphere and its error.
  nlohmann::json fixed;
  for (const char* k : {"youngs_modulus_pa", "creep_per_s", "yield_strain", "viscosity_s"}) fixed[k] = {found[k], found[k]};
  const std::string ranges = write(d / "fixed.json", fixed.dump());
  const CliRun v = thermoform("calibrate --mold " + hemi + " --measured " + h.measured + " --params " + h.params +
                              " --ranges " + ranges + " --out " + (d / "HEMI_PARAMS.json").string() +
                              " --grid 1 --refine-evaluations 0 --final-candidates 1" + tri);
  ASSERT_EQ(v.exit_code, 0) << v.output;
  const double prediction_error = read_json(d / "HEMI_PARAMS_report.json")["best_error_mm"].get<double>();
  std::printf("calibration error (pyramid) %.4f mm at %s, prediction error (hemisphere) %.4f mm\n", calibration_error,
              fixed.dump().c_str(), prediction_error);
  EXPECT_LE(prediction_error, 1.25 * calibration_error);
}
