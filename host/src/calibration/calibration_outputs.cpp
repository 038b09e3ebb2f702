#include "calibration_outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tf/host/calibration/calibration_plots.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"

namespace tf::host::calibration {

namespace fs = std::filesystem;

namespace {

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw sim::Error(path + ": cannot write it (is the folder writable?)");
}

std::string num(double x) {
  if (!std::isfinite(x)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", x);
  return b;
}

nlohmann::json summary(const SearchSpace& s, const Evaluation& e) {
  nlohmann::json p = nlohmann::json::object();
  for (size_t d = 0; d < s.ranges.size() && d < e.values.size(); ++d) p[s.ranges[d].name] = e.values[d];
  auto fin = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return {{"parameters", p}, {"triangles", e.triangles}, {"error_mm", fin(e.error_mm)},
          {"unregistered_error_mm", fin(e.unregistered_mm)},
          {"translation_mm", {e.translation_mm.x(), e.translation_mm.y(), e.translation_mm.z()}},
          {"wall_s", e.wall_s}, {"completed", e.completed}, {"termination", e.termination}};
}

}  // namespace

std::vector<std::string> write_calibration_outputs(const CalibrateOptions& o, const CalibrationInputs& in,
                                                   const CalibrateResult& r) {
  const fs::path out(o.out_path);
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  const std::string stem = (dir / out.stem()).string();
  std::vector<std::string> files;

  write_text(o.out_path, sim::params_to_json_text(r.params));
  files.push_back(o.out_path);

  // An ostringstream, not string concatenation: GCC 12 warns falsely on chains of + (bug 105329).
  std::ostringstream csv;
  csv << "stage,index";
  for (const auto& rg : in.space.ranges) csv << ',' << rg.name;
  csv << ",triangles,error_mm,unregistered_error_mm,translation_x_mm,translation_y_mm,translation_z_mm,wall_s,completed,"
         "termination\n";
  for (const Evaluation& e : r.evaluations) {
    csv << e.stage << ',' << e.index;
    for (double v : e.values) csv << ',' << num(v);
    std::string term = e.termination;
    for (char& c : term)
      if (c == '"' || c == '\n') c = '\'';
    csv << ',' << e.triangles << ',' << num(e.error_mm) << ',' << num(e.unregistered_mm) << ',' << num(e.translation_mm.x())
        << ',' << num(e.translation_mm.y()) << ',' << num(e.translation_mm.z()) << ',' << num(e.wall_s) << ','
        << (e.completed ? 1 : 0) << ",\"" << term << "\"\n";
  }
  write_text(stem + "_errors.csv", csv.str());
  files.push_back(stem + "_errors.csv");

  nlohmann::json rep = {
      {"mold", o.mold_path}, {"measured", o.measured_path}, {"params", o.out_path},
      {"search_space", in.space.describe()},
      {"grid_best", summary(in.space, r.grid_best)}, {"local_search_best", summary(in.space, r.refined_best)},
      {"grid_best_full_resolution", summary(in.space, r.grid_best_full)},
      {"local_search_best_full_resolution", summary(in.space, r.refined_best_full)},
      {"local_search_bests", [&] {
         nlohmann::json a = nlohmann::json::array();
         for (const auto& e : r.local_search_bests) a.push_back(summary(in.space, e));
         return a;
       }()},
      {"final_candidates", [&] {
         nlohmann::json a = nlohmann::json::array();
         for (const auto& e : r.final_candidates) a.push_back(summary(in.space, e));
         return a;
       }()},
      {"chosen", summary(in.space, r.chosen)}, {"best_error_mm", r.chosen.error_mm},
      {"final_stage", {{"candidates", r.final_candidates.size()}, {"discrepancy_probes", r.discrepancy_probes}, {"discrepancy_samples", r.discrepancy_samples},
                       {"discrepancy_margin_mm", r.discrepancy_margin_mm}, {"tolerance_mm", o.same_tolerance_mm},
                       {"left_unchecked_by_final_max", r.final_left_unchecked}}},
      {"simulations_run", r.simulations_run}, {"simulations_from_state", r.simulations_reused},
      {"simulations_stopped_early", std::count_if(r.evaluations.begin(), r.evaluations.end(), [](const Evaluation& e) {
         return e.termination.rfind("stopped early", 0) == 0;
       })},
      {"wall_s", r.wall_s}, {"measured_points", in.measured.points.size()}};
  write_text(stem + "_report.json", rep.dump(1) + "\n");
  files.push_back(stem + "_report.json");

  if (!r.chosen.point_error_mm.empty()) {
    sim::write_png(render_error_histogram(r.chosen.point_error_mm, r.chosen.error_mm), stem + "_histogram.png");
    files.push_back(stem + "_histogram.png");
    sim::write_png(render_error_map(in.measured, r.chosen.point_error_mm), stem + "_error_map.png");
    files.push_back(stem + "_error_map.png");
  }
  return files;
}

}  // namespace tf::host::calibration
