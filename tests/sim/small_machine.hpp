#pragma once
// The small machine the forming and calibration tests share: a 120 x 130 mm sheet over a 60 mm
// deep chamber with 0.2 s of relaxation, room for the 60 x 60 x 30 mm test pyramid and the
// cone with a margin to the clamp, and a fast run. The paper's material otherwise.
#include "tf/sim/params.hpp"

namespace tf::sim::test {

inline Params small_machine() {
  Params p;
  p.sheet_width_mm = 120;
  p.sheet_length_mm = 130;
  p.chamber_depth_mm = 60;
  p.relaxation_time_s = 0.2;
  return p;
}

}  // namespace tf::sim::test
