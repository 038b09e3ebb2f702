// Benchmark: dense flow at 2048 x 2048 on the calibration pattern, each method on the pairs
// of tests/vision (a smooth 40 px warp; a roughly aligned scan: 150 px, blur, noise, lighting,
// colour cast), median of --runs, with the end-point error beside the time.
//   build/bin/bench_vision_flow [--runs 3] [--size 2048] [--brox]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "../tests/vision/vision_test_images.hpp"
#include "tf/vision/optical_flow.hpp"

using namespace tf::vision;

int main(int argc, char** argv) {
  CLI::App app{"dense flow benchmark on the calibration pattern"};
  int runs = 3, n = 2048;
  bool brox = false;
  app.add_option("--runs", runs, "runs per method and pair (median reported)");
  app.add_option("--size", n, "image side in pixels");
  app.add_flag("--brox", brox, "include the paper's Brox pyramid (slow)");
  CLI11_PARSE(app, argc, argv);

  const PatternOptions po = test_images::square_pattern_options(n, 21);
  const PatternLayout L = pattern_layout(po);
  const cv::Mat ref = test_images::rgb_mat(render_pattern(L, po));
  struct Pair { const char* name; cv::Mat img; FlowField truth; std::vector<std::uint8_t> mask; };
  std::vector<Pair> pairs(2);
  pairs[0].name = "smooth 40 px";
  test_images::warp_by(ref, test_images::SmoothWarp::random(n, n, 40.0, 4, 0, 0, 0, 11).waves_up_to(40.0, n, n), pairs[0].img, pairs[0].truth);
  pairs[1].name = "scan-like 150 px";
  test_images::warp_by(ref, test_images::SmoothWarp::random(n, n, 40.0, 3, 4.0 * M_PI / 180, 90, -60, 21), pairs[1].img, pairs[1].truth);
  pairs[1].img = test_images::degrade(pairs[1].img, 1.2, 3.0, 5);
  for (Pair& p : pairs) {
    p.mask = test_images::inside_mask(p.truth, 48);
    test_images::exclude_marks(p.mask, L, n);
  }
  std::vector<FlowMethod> methods = {FlowMethod::kLargeDisplacement, FlowMethod::kDis};
  if (brox) methods.push_back(FlowMethod::kBrox);
  std::printf("%d x %d, median of %d runs\n%-18s %-6s %9s %9s %12s %12s\n", n, n, runs, "pair", "method", "wall s", "CPU s",
              "EPE mean px", "EPE p95 px");
  for (const Pair& p : pairs)
    for (FlowMethod m : methods) {
      std::vector<double> t, cpu;
      EndPointError e;
      FlowReport last;
      FlowOptions o;
      o.method = m;
      for (int r = 0; r < (m == FlowMethod::kBrox ? 1 : runs); ++r) {
        FlowReport rep;
        const FlowField f = compute_flow(test_images::image_of(ref), test_images::image_of(p.img), o, &rep);
        t.push_back(rep.seconds);
        cpu.push_back(rep.cpu_seconds);
        e = end_point_error(f, p.truth, p.mask);
        last = rep;
      }
      std::sort(t.begin(), t.end());
      std::sort(cpu.begin(), cpu.end());
      std::printf("%-18s %-6s %9.2f %9.2f %12.3f %12.3f\n", p.name, flow_method_name(m).c_str(), t[t.size() / 2], cpu[cpu.size() / 2],
                  e.mean, e.p95);
      for (const auto& [stage, s] : last.stage_cpu_seconds) std::printf("    %-40s %6.2f CPU s\n", stage.c_str(), s);
    }
  return 0;
}
