// bench_prepare_relief: `thermoform prepare` end to end on a textured relief height field
// (issue 10), stage by stage, for a large relief and, as the baseline in the same process, one
// with a quarter of its triangles. Also times the new mold work on its own: closing the open
// surface (skirt + bottom) and the check of each mold against its boolean.
//   build/bin/bench_prepare_relief [--cells N] [--triangles T] [--max-wall-time-s S] [--runs R]
// --cells 224 gives 2 x 224² = 100 352 triangles; the baseline has cells / 2.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "tf/host/prepare.hpp"
#include "tf/sim/mesh/close_surface.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mold/mold.hpp"

namespace fs = std::filesystem;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
double seconds(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string write_relief(const fs::path& dir, int cells) {
  tf::sim::Image t;
  t.width = t.height = 64;
  for (int i = 0; i < 64 * 64; ++i) {
    const bool dark = ((i / 64) / 8 + (i % 64) / 8) % 2;
    t.rgb.insert(t.rgb.end(), {static_cast<std::uint8_t>(dark ? 30 : 230), 120, static_cast<std::uint8_t>(dark ? 200 : 40)});
  }
  tf::sim::write_png(t, (dir / "skin.png").string());
  tf::sim::ObjWriteOptions wo;
  wo.texture_path = "skin.png";
  const std::string path = (dir / ("relief" + std::to_string(cells) + ".obj")).string();
  tf::sim::write_obj(tf::sim::make_relief_surface(0.15, 0.015, cells), path, wo);
  return path;
}

// One relief: prepare `runs` times (median per stage), then the closing and the checks alone.
void bench(const fs::path& dir, int cells, int triangles, double max_wall, int runs) {
  const std::string model = write_relief(dir, cells);
  std::printf("relief 150 x 150 x 15 mm, %d triangles, sheet %d triangles, %d run(s)\n", 2 * cells * cells,
              triangles, runs);
  std::map<std::string, std::vector<double>> stages;
  std::vector<std::string> order;
  tf::host::PrepareResult r;
  for (int k = 0; k < runs; ++k) {
    tf::host::PrepareOptions o;
    o.model_path = model;
    o.out_dir = (dir / ("out" + std::to_string(cells))).string();
    o.triangles = triangles;
    o.max_wall_time_s = max_wall;
    o.print.dpi = 150;
    const double total = seconds([&] { r = tf::host::run_prepare(o); });
    for (const auto& s : r.stages) {
      if (stages[s.name].empty() && k == 0) order.push_back(s.name);
      stages[s.name].push_back(s.wall_time_s);
    }
    stages["total"].push_back(total);
  }
  order.push_back("total");
  for (const auto& n : order) std::printf("  %-10s %8.3f s\n", n.c_str(), median(stages[n]));
  std::printf("  surface %s, simulation %s, formable %s, %zu findings, thinnest %.3f mm, mold error: %s\n",
              r.surface_kind.c_str(), r.simulation_completed ? "completed" : "stopped early",
              r.formable ? "yes" : "no", r.formability.findings.size(), r.formability.thinnest_wall_mm,
              r.mold_error.empty() ? "none" : r.mold_error.c_str());

  // The closing and the checks on their own (the model placed as prepare places it).
  tf::sim::Mesh m = tf::sim::make_relief_surface(0.15, 0.015, cells);
  m.V.col(2).array() -= m.V.col(2).minCoeff();
  std::vector<double> close_s, neg_s, neg_check_s, pos_s, pos_check_s;
  for (int k = 0; k < std::max(runs, 3); ++k) {
    tf::sim::SurfaceClosing c;
    close_s.push_back(seconds([&] { c = tf::sim::close_open_surface(m); }));
    tf::sim::MoldResult neg, pos;
    neg_s.push_back(seconds([&] { neg = tf::sim::make_negative_mold(c.mesh); }));
    neg_check_s.push_back(seconds([&] { tf::sim::check_mold(neg.mesh, neg.volume_m3, "negative", "bench"); }));
    pos_s.push_back(seconds([&] { pos = tf::sim::make_positive_mold(c.mesh); }));
    pos_check_s.push_back(seconds([&] { tf::sim::check_mold(pos.mesh, pos.volume_m3, "positive", "bench"); }));
  }
  std::printf("  alone (median of %zu): close %.3f s; negative mold %.3f s of which its check %.3f s (%.0f %%); "
              "positive mold %.3f s of which its check %.3f s (%.0f %%)\n",
              close_s.size(), median(close_s), median(neg_s), median(neg_check_s),
              100 * median(neg_check_s) / median(neg_s), median(pos_s), median(pos_check_s),
              100 * median(pos_check_s) / median(pos_s));
}

}  // namespace

int main(int argc, char** argv) {
  int cells = 224, triangles = 10000, runs = 1;
  double max_wall = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--cells")) cells = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--triangles")) triangles = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--max-wall-time-s")) max_wall = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: bench_prepare_relief [--cells N] [--triangles T] [--max-wall-time-s S] [--runs R]\n");
      return 2;
    }
  }
  if (argc % 2 == 0 || cells < 4 || runs < 1) {
    std::fprintf(stderr, "usage: bench_prepare_relief [--cells N] [--triangles T] [--max-wall-time-s S] [--runs R]\n");
    return 2;
  }
  const fs::path dir = fs::temp_directory_path() / ("tf_bench_prepare_relief_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  bench(dir, cells / 2, triangles, max_wall, runs);  // baseline: a quarter of the triangles
  bench(dir, cells, triangles, max_wall, runs);
  fs::remove_all(dir);
  return 0;
}
