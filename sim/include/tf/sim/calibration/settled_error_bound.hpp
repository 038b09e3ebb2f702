#pragma once
// A lower bound of a simulation's final measured error while it is still running (issue 15's
// early stop): a measured point whose sheet triangle has three settled vertices already sits at
// its final simulated position, so its distance term is final. Settled: glued (glued vertices
// stay where they touched the mold), or clamped once the mold has stopped rising (the vacuum
// phase; the result is in the mold's frame). With S the settled points, W the total weight of all points the
// error counts and F_S(t) = Σ_S w_i |r_i + t| (r_i = simulated − measured), the final error is
// min_{|t|≤R} F(t) / W ≥ min_{|t|≤R} F_S(t) / W, because every other term is ≥ 0 for every t;
// the translation that minimises the whole is not known yet, so the bound takes the minimum of
// the settled part over every allowed translation. That minimum is itself bounded from below
// exactly (not by trusting an iterative minimiser's convergence): F_S is convex, so for any t_k
// in the ball and a subgradient g there, F_S(t) ≥ F_S(t_k) + g·(t − t_k) ≥ F_S(t_k) − g·t_k − R|g|
// for every |t| ≤ R; t_k is the projected Weiszfeld minimiser of measured_error.hpp, where the
// gap R|g| + g·t_k vanishes at the optimum.
#include <vector>

#include "tf/sim/calibration/measured.hpp"
#include "tf/sim/forming/forming.hpp"

namespace tf::sim {

class SettledErrorBound {
 public:
  SettledErrorBound(const MeasuredSheet& measured, double max_translation_mm = 2.0);
  // The bound (mm) for the sheet of this step; 0 while nothing is settled.
  double lower_bound_mm(const FormingStep& step);
  int settled_points() const { return settled_; }  // at the last call

 private:
  struct Located {
    int face = -1;
    Eigen::Vector3d bary{0, 0, 0};
  };
  void locate(const FormingStep& step);
  const MeasuredSheet& measured_;
  double max_translation_mm_;
  std::vector<Located> located_;  // per measured point, located on the first call
  double total_weight_ = 0;       // of the points measured_error counts
  int settled_ = 0;
};

}  // namespace tf::sim
