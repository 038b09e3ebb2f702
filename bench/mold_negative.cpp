// bench_mold_negative: the negative mold of a ~100K-triangle bumpy dome (issue 5 target:
// under 20 s). Prints the median over repeated runs of the whole make_negative_mold and of its
// two parts (checking/repairing the solid, the corefinement difference).
//   build/bin/bench_mold_negative [--runs N] [--rings R] [--segments S]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <vector>

#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/mold_boolean.hpp"
#include "tf/sim/mold/mold_shapes.hpp"

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
// Wall time, and the process's CPU time over the same call in `cpu` (all threads): on a
// machine shared with other jobs the wall time includes waiting for a core.
template <class F>
double seconds(F&& f, double* cpu = nullptr) {
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  f();
  if (cpu) *cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  int runs = 5, rings = 160, segments = 313;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rings")) rings = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--segments")) segments = std::atoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: bench_mold_negative [--runs N] [--rings R] [--segments S]\n");
      return 2;
    }
  }
  if (argc % 2 == 0) {
    std::fprintf(stderr, "usage: bench_mold_negative [--runs N] [--rings R] [--segments S]\n");
    return 2;
  }
  const tf::sim::Mesh model = tf::sim::make_bumpy_dome(0.04, 0.06, rings, segments);
  std::printf("model: bumpy dome r = 40 mm, %d triangles; %d runs\n", model.num_faces(), runs);
  std::vector<double> total, total_cpu, prepare, boolean;
  int mold_faces = 0;
  for (int r = 0; r < runs; ++r) {
    double cpu = 0;
    total.push_back(seconds([&] { mold_faces = tf::sim::make_negative_mold(model).mesh.num_faces(); }, &cpu));
    total_cpu.push_back(cpu);
    tf::sim::Mesh solid;
    std::vector<std::string> repairs;
    prepare.push_back(seconds([&] { solid = tf::sim::prepare_solid(model, "bench", {}, repairs); }));
    const tf::sim::Bounds b = tf::sim::bounds(solid.V);
    const tf::sim::Mesh box = tf::sim::make_box({b.min.x() - 0.003, b.min.y() - 0.003, 0.0},
                                                {b.max.x() + 0.003, b.max.y() + 0.003, b.max.z() + 0.003});
    boolean.push_back(seconds([&] { tf::sim::solid_difference(box, solid); }));
    std::printf("run %d: total %.3f s (CPU %.3f s), prepare %.3f s, difference %.3f s\n", r + 1, total.back(), total_cpu.back(), prepare.back(),
                boolean.back());
  }
  std::printf("median make_negative_mold: %.3f s wall, %.3f s CPU (mold %d triangles)\n", median(total),
              median(total_cpu), mold_faces);
  std::printf("median prepare_solid (repair checks incl. self-intersection test): %.3f s\n", median(prepare));
  std::printf("median corefinement difference: %.3f s\n", median(boolean));
  return 0;
}
