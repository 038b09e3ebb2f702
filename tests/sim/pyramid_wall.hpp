#pragma once
// The formed wall thickness the convergence tests compare (test_forming_convergence,
// test_forming_hardening_step): band medians of h/h0 on the walls (a single crushed or torn face
// cannot move them), the thinnest band, the thinnest face and, on the test pyramid, the thinnest
// 5 mm patch; and the step limits scaled together for a time-step study.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cone_mold.hpp"
#include "small_machine.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"

namespace tf::sim::test {

struct WallThickness {
  std::vector<double> bands;  // h/h0 medians
  double thinnest_band = 0;
  double thinnest_face = 0;
  double thinnest_patch = 0;  // pyramid only (pyramid_wall)
  std::vector<int> steps;     // accepted steps per phase (relaxation, raise, vacuum)
};

// The convergence tests' step limits (scale 1) times `scale`: relaxation, raise, vacuum step, the
// vacuum move bound (else it, not the step limit, sets the vacuum steps) and the gluing-squeeze
// limit (the vacuum's steps are sized from the squeeze, a step aiming at half this limit,
// forming.cpp, so it is a step limit too) together.
inline SimulationOptions scaled_steps(int triangles, double scale) {
  SimulationOptions o;
  o.target_triangles = triangles;
  o.max_step_relaxation_s = 0.02 * scale;
  o.max_raise_step_m = 1e-3 * scale;
  o.max_step_vacuum_s = 1e-3 * scale;
  o.max_vacuum_move_spacings = 1.0 * scale;
  o.max_glue_squeeze = 0.05 * scale;
  return o;
}

// The 60 x 60 x 30 mm pyramid on the small machine, formed with strain hardening `hardening`
// (Params::plastic_hardening_ratio). Faces glued to its walls (all corners glued, centroid over
// the base and above 10 % of the height), in three height bands up to 90 %; and the thinnest
// 5 mm patch of them: the least area-weighted mean h/h0 over the wall faces within 5 mm of a wall
// face's centroid (a wall thickness a gauge could read, where the single face carries the
// lattice's scatter).
inline WallThickness pyramid_wall(const SimulationOptions& o, const Params& p) {
  const double base = 0.06, height = 0.03, h0 = p.sheet_thickness_mm * 1e-3;
  const FormingResult r = simulate_forming(make_pyramid_mold(base, height), p, o);
  EXPECT_TRUE(r.completed) << r.termination;
  const int bins = 3;
  std::vector<std::vector<double>> band(bins);
  std::vector<int> wall;
  WallThickness t;
  for (const PhaseReport& ph : r.phases) t.steps.push_back(ph.steps);
  t.thinnest_face = 1e9;
  for (int f = 0; f < r.F.rows(); ++f) {
    const bool glued = all_corners_glued(r, f);
    const Eigen::Vector3d c = formed_centroid(r, f);
    const double u = c.z() / height;
    if (!glued || u < 0.1 || u >= 0.9 || std::max(std::abs(c.x()), std::abs(c.y())) > base / 2) continue;
    const double h = r.thickness_m[f] / h0;
    band[static_cast<int>((u - 0.1) / 0.8 * bins)].push_back(h);
    t.thinnest_face = std::min(t.thinnest_face, h);
    wall.push_back(f);
  }
  for (auto& b : band) t.bands.push_back(median_of(b));
  t.thinnest_band = *std::min_element(t.bands.begin(), t.bands.end());
  t.thinnest_patch = 1e9;
  for (int f : wall) {
    const Eigen::Vector3d cf = formed_centroid(r, f);
    double volume = 0, area = 0;
    for (int g : wall) {
      if ((formed_centroid(r, g) - cf).norm() >= 5e-3) continue;
      const Eigen::Vector3d a = r.formed.row(r.F(g, 0)), b = r.formed.row(r.F(g, 1)), c = r.formed.row(r.F(g, 2));
      const double A = 0.5 * (b - a).cross(c - a).norm();
      volume += r.thickness_m[g] / h0 * A;
      area += A;
    }
    t.thinnest_patch = std::min(t.thinnest_patch, volume / area);
  }
  return t;
}

inline WallThickness pyramid_wall(const SimulationOptions& o, double hardening = 0) {
  Params p = small_machine();
  p.plastic_hardening_ratio = hardening;
  return pyramid_wall(o, p);
}

}  // namespace tf::sim::test
