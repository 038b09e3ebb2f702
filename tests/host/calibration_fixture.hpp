#pragma once
// A small calibration problem for the host tests: a 60 x 60 x 30 mm pyramid under a
// 120 x 130 mm sheet over a 60 mm chamber, and MEASURED.json made by the simulator itself at
// known parameters, with a known mold offset and Gaussian noise per coordinate.
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.hpp"
#include "tf/sim/calibration/synthetic_measurement.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "sim/small_machine.hpp"

namespace tf::host::test {

inline std::string calibration_pyramid_obj() {
  return "v -30 -30 0\nv 30 -30 0\nv 30 30 0\nv -30 30 0\nv 0 0 30\n"
         "f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 1 3 2\nf 1 4 3\n";
}

inline tf::sim::Params calibration_machine() { return tf::sim::test::small_machine(); }

struct SyntheticMeasurement {
  std::string mold, params, measured;
  Eigen::Vector3d offset_mm;
};

// Simulates `truth` at `triangles`, samples the formed sheet at a grid of flat points (every
// `spacing_mm`), shifts by offset and adds N(0, noise_mm) per coordinate.
// mold_path: the mold to simulate ("" writes the pyramid above into dir).
inline SyntheticMeasurement make_synthetic_measurement(const std::filesystem::path& dir, const tf::sim::Params& truth,
                                                       int triangles, const Eigen::Vector3d& offset_mm, double noise_mm,
                                                       double spacing_mm = 4.0, const std::string& mold_path = "",
                                                       const std::string& measured_name = "MEASURED.json") {
  SyntheticMeasurement s;
  s.offset_mm = offset_mm;
  s.mold = mold_path.empty() ? write(dir / "pyramid.obj", calibration_pyramid_obj()) : mold_path;
  s.params = write(dir / "machine.json", tf::sim::params_to_json_text(calibration_machine()));
  const tf::sim::Mesh mold = tf::sim::load_model(s.mold);
  tf::sim::SimulationOptions so;
  so.target_triangles = triangles;
  so.use_cholmod = false;
  const tf::sim::FormingResult r = tf::sim::simulate_forming(mold, truth, so);
  EXPECT_TRUE(r.completed) << r.termination;
  tf::sim::SyntheticMeasurementOptions mo;
  mo.spacing_mm = spacing_mm;
  mo.offset_mm = offset_mm;
  mo.noise_mm = noise_mm;
  tf::sim::MeasuredSheet m = tf::sim::synthetic_measurement(r, truth, mo);
  m.mold = std::filesystem::path(s.mold).filename().string();
  s.measured = write(dir / measured_name, tf::sim::measured_to_json_text(m));
  return s;
}

inline nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace tf::host::test
