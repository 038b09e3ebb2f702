// The early stop's lower bound (sim/calibration/settled_error_bound.hpp) watched through
// simulate_forming's step observer: every bound during a run is at most the run's final
// measured error, it rises to that error once every measured point is settled, and an observer
// that asks to stop ends the run there (completed = false).
#include <gtest/gtest.h>

#include <algorithm>

#include "tf/sim/calibration/measured_error.hpp"
#include "tf/sim/calibration/settled_error_bound.hpp"
#include "tf/sim/calibration/synthetic_measurement.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "small_machine.hpp"

namespace tf::sim {
namespace {

using test::small_machine;

struct Case {
  Mesh mold = make_pyramid_mold(0.06, 0.03);
  MeasuredSheet measured;
  Params other;  // parameters that miss the data by a few tenths of a millimetre
  SimulationOptions so;
};

Case make_case() {
  Case c;
  c.so.target_triangles = 1500;  // coarser sheets glue almost all in the one last step
  c.so.use_cholmod = false;
  Params truth = small_machine();
  truth.youngs_modulus_pa = 3.4e6;
  truth.yield_strain = 0.083;
  SyntheticMeasurementOptions mo;
  mo.offset_mm = {0.6, -0.8, 0};  // the bound must hold for every translation within 2 mm
  mo.noise_mm = 0.1;
  c.measured = synthetic_measurement(simulate_forming(c.mold, truth, c.so), truth, mo);
  c.other = small_machine();
  c.other.youngs_modulus_pa = 1.5e6;
  c.other.yield_strain = 0.04;
  return c;
}

TEST(SettledErrorBound, NeverExceedsTheFinalErrorReachesItAndStopsARunThatCannotWin) {
  Case c = make_case();
  SettledErrorBound bound(c.measured);
  std::vector<double> bounds;
  std::vector<int> settled;
  c.so.step_observer = [&](const FormingStep& s) {
    bounds.push_back(bound.lower_bound_mm(s));
    settled.push_back(bound.settled_points());
    return false;
  };
  const FormingResult r = simulate_forming(c.mold, c.other, c.so);
  ASSERT_TRUE(r.completed) << r.termination;
  const MeasuredError e = measured_error(r, c.measured);
  ASSERT_GT(bounds.size(), 2u);
  const double highest = *std::max_element(bounds.begin(), bounds.end());
  std::printf("final error %.4f mm over %d points; %zu steps; bounds of the last three steps %.4f %.4f %.4f mm\n",
              e.mean_mm, e.used_points, bounds.size(), bounds[bounds.size() - 3], bounds[bounds.size() - 2], bounds.back());
  EXPECT_GT(e.mean_mm, 0.25) << "the case must miss the data by more than the noise";
  EXPECT_LE(highest, e.mean_mm + 1e-9);
  EXPECT_EQ(bounds.front(), 0.0) << "nothing is glued after the first relaxation step";
  // All settled at the end (glued, or clamped): the bound is the error itself, up to the
  // minimiser's gap.
  ASSERT_EQ(settled.back(), e.used_points);
  EXPECT_NEAR(bounds.back(), e.mean_mm, 1e-6);

  // Stopping: a threshold the bound crosses before the last step ends the run right there.
  const auto k = std::find_if(bounds.begin(), bounds.end(), [&](double b) { return b > 0.25 * e.mean_mm; }) - bounds.begin();
  ASSERT_LT(k, static_cast<long>(bounds.size()) - 1) << "the bound must rise before the last step";
  const double threshold = 0.5 * (bounds[k] + bounds[k - 1]);
  SettledErrorBound bound2(c.measured);
  int steps = 0;
  double at_stop = 0;
  c.so.step_observer = [&](const FormingStep& s) {
    ++steps;
    at_stop = bound2.lower_bound_mm(s);
    return at_stop > threshold;
  };
  const FormingResult stopped = simulate_forming(c.mold, c.other, c.so);
  EXPECT_FALSE(stopped.completed);
  EXPECT_NE(stopped.termination.find("step observer"), std::string::npos) << stopped.termination;
  EXPECT_EQ(steps, k + 1);
  EXPECT_EQ(at_stop, bounds[k]);
  std::printf("stopped after %d of %zu steps at a bound of %.4f mm\n", steps, bounds.size(), at_stop);
}

}  // namespace
}  // namespace tf::sim
