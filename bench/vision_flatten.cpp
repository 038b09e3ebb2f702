// Benchmark: ARAP flattening of a scan-sized surface (a dome on a grid, about --triangles
// triangles), factorising once against CGAL's stock solver traits (a factorisation per solve)
// in the same process; medians of --runs, with factorisation and solve counts.
//   build/bin/bench_vision_flatten [--triangles 100000] [--runs 3]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tf/vision/flatten.hpp"

using namespace tf::vision;

int main(int argc, char** argv) {
  CLI::App app{"ARAP flattening benchmark"};
  int triangles = 100000, runs = 3;
  bool baseline = true;
  app.add_option("--triangles", triangles, "about this many triangles");
  app.add_option("--runs", runs, "runs per variant (median reported)");
  app.add_flag("!--no-baseline", baseline, "skip CGAL's stock traits");
  CLI11_PARSE(app, argc, argv);
  const int n = std::max(2, static_cast<int>(std::lround(std::sqrt(triangles / 2.0))));
  tf::sim::Vertices V((n + 1) * (n + 1), 3);
  const double half = 100.0;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -half + 2 * half * i / n, y = -half + 2 * half * j / n, t = 1 - (x * x + y * y) / (60.0 * 60.0);
      V.row(j * (n + 1) + i) << x, y, t > 0 ? 35.0 * t * t : 0.0;
    }
  tf::sim::Faces F(2 * n * n, 3);
  for (int j = 0, f = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      F.row(f++) << a, b, d;
      F.row(f++) << a, d, c;
    }
  std::printf("%lld triangles, %lld vertices, median of %d runs\n", (long long)F.rows(), (long long)V.rows(), runs);
  for (int variant = 0; variant < (baseline ? 2 : 1); ++variant) {
    FlattenOptions o;
    o.factor_once = variant == 0;
    std::vector<double> t;
    FlattenResult r;
    for (int k = 0; k < runs; ++k) {
      r = flatten_arap(V, F, "bench", o);
      t.push_back(r.seconds);
    }
    std::sort(t.begin(), t.end());
    std::printf("%-28s %8.2f s  %3d factorisations  %3d solves\n", o.factor_once ? "factorise once" : "CGAL stock traits",
                t[t.size() / 2], r.factorisations, r.solves);
  }
  return 0;
}
