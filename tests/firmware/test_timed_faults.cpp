// Faults that need time: each detected after its stated period and not before.
#include <gtest/gtest.h>

#include "fw_rig.hpp"

using namespace tf::fw;
using tf::fw::testing::Rig;

namespace {
// Time from `since` to the tick that latched the fault (the rig's t is one tick ahead).
double seen_after(const Rig& r, double since) { return r.t - kTickPeriodS - since; }

void start_heat(Rig& r) {
  r.in.sheet_clamped = true;
  r.tick();
  r.command(Command::kStart);
  ASSERT_EQ(r.state(), State::kHeat);
}
}  // namespace

TEST(TimedFaults, SheetNoRiseAfterTheWatchPeriod) {
  Rig r;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  const double t0 = r.t - kTickPeriodS;
  r.in.sheet_temperature_c.value = 60;  // the sheet sits at 60 °C, no gain
  ASSERT_TRUE(r.run_until_state(State::kFault, 200));
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kSheetNoRise);
  // The first reading in Heat was 25 °C; the 60 °C step counts as a gain at the next tick,
  // so the watch restarts there; the fault comes one watch period after that.
  EXPECT_NEAR(seen_after(r, t0), r.cfg.runaway_check_gain_time_s + kTickPeriodS, 2.5 * kTickPeriodS);
}

TEST(TimedFaults, SheetRisingJustEnoughNeverTrips) {
  Rig r;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  // 2.2 °C per 60 s: just above the required 2 °C per watch period.
  const double rate = 2.2 / r.cfg.runaway_check_gain_time_s;
  const double t0 = r.t;
  while (r.t - t0 < 300) {
    r.in.sheet_temperature_c.value = 25 + rate * (r.t - t0);
    r.tick();
  }
  EXPECT_EQ(r.state(), State::kHeat);
  // 1.8 °C per period: trips within two periods.
  Rig s;
  s.in.recipe.heat_timeout_s = 1000;
  start_heat(s);
  const double slow = 1.8 / s.cfg.runaway_check_gain_time_s;
  const double t1 = s.t;
  while (s.t - t1 < 130 && s.state() == State::kHeat) {
    s.in.sheet_temperature_c.value = 25 + slow * (s.t - t1);
    s.tick();
  }
  EXPECT_EQ(s.state(), State::kFault);
  EXPECT_EQ(s.core.outputs().fault_cause, FaultCause::kSheetNoRise);
}

TEST(TimedFaults, SheetBelowTargetAfterMaxError) {
  Rig r;
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 500;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  r.in.sheet_temperature_c.value = 160;  // reached
  r.run_for(1.0);
  // 10 °C below (target − hysteresis): error grows 10 °C·s per second → 300 / 10 = 30 s.
  r.in.sheet_temperature_c.value = 160 - r.cfg.runaway_hysteresis_c - 10;
  const double t0 = r.t;
  ASSERT_TRUE(r.run_until_state(State::kFault, 100));
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kSheetBelowTarget);
  EXPECT_NEAR(seen_after(r, t0), r.cfg.runaway_max_error_c_s / 10.0, 1.5 * kTickPeriodS);
}

TEST(TimedFaults, SheetDipThatRecoversIsNotAFault) {
  Rig r;
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 500;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  r.in.sheet_temperature_c.value = 160;
  r.run_for(1.0);
  for (int i = 0; i < 5; ++i) {  // 25 s at 10 °C below, then back: the error resets
    r.in.sheet_temperature_c.value = 145;
    r.run_for(25);
    r.in.sheet_temperature_c.value = 158;
    r.run_for(5);
  }
  EXPECT_EQ(r.state(), State::kHeat);
}

TEST(TimedFaults, LoopBreakAtFullOutputWithoutRise) {
  Rig r;
  r.in.recipe.zone_percent = {100, 10, 10, 10};
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 500;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  const double t0 = r.t;
  // The sheet rises fast enough for the sheet watch; zone 0 stays flat at 100 °C.
  r.in.zones[0].temperature_c.value = 100;
  while (r.state() == State::kHeat && r.t - t0 < 120) {
    r.in.sheet_temperature_c.value = 25 + 0.1 * (r.t - t0);
    r.tick();
  }
  ASSERT_EQ(r.state(), State::kFault);
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kLoopBreak);
  EXPECT_EQ(r.core.outputs().fault_zone, 0);
  EXPECT_NEAR(seen_after(r, t0), r.cfg.loop_break_time_s, 2.5 * kTickPeriodS);
}

TEST(TimedFaults, LoopBreakNotWhileTheZoneWarms) {
  Rig r;
  r.in.recipe.zone_percent = {100, 10, 10, 10};
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 200;
  r.in.recipe.heat_timeout_s = 1000;
  start_heat(r);
  const double t0 = r.t;
  while (r.t - t0 < 180) {
    r.in.sheet_temperature_c.value = 25 + 0.1 * (r.t - t0);
    r.in.zones[0].temperature_c.value = 25 + 0.06 * (r.t - t0);  // 3.6 °C per 60 s > 3 °C band
    r.tick();
  }
  EXPECT_EQ(r.state(), State::kHeat);
}

TEST(TimedFaults, InferredSsrShortOnlyAfterSettleWithAllOutputsOff) {
  Rig r;
  r.tick();
  const double t0 = r.t;
  // Rising 1 °C/s from the start: ignored during the settle time, then 5 °C above the
  // lowest reading since → fault at settle + 5 s.
  while (r.state() != State::kFault && r.t - t0 < 60) {
    r.in.zones[2].temperature_c.value = 25 + 1.0 * (r.t - t0);
    r.tick();
  }
  ASSERT_EQ(r.state(), State::kFault);
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kSsrShort);
  EXPECT_EQ(r.core.outputs().fault_zone, 2);
  EXPECT_NEAR(seen_after(r, t0), r.cfg.ssr_short_settle_s + r.cfg.ssr_short_rise_c, 2.5 * kTickPeriodS);
}

TEST(TimedFaults, CoolingAfterHeatingIsNotAnSsrShort) {
  Rig r;
  r.in.recipe.cool_s = 100;
  for (int z = 0; z < 4; ++z) r.in.zones[static_cast<std::size_t>(z)].temperature_c.value = 300;
  ASSERT_TRUE(r.drive_to(State::kCool));  // heaters off since Raise, < 1 s ago
  const double t0 = r.t;
  while (r.t - t0 < 60) {  // zones cool, after a 2 °C overshoot in the first 10 s (sensor lag)
    const double dt = r.t - t0;
    const double v = dt < 10 ? 300 + 0.2 * dt : 302 - 0.5 * (dt - 10);
    for (int z = 0; z < 4; ++z) r.in.zones[static_cast<std::size_t>(z)].temperature_c.value = v;
    r.tick();
  }
  EXPECT_EQ(r.state(), State::kCool);
  // The same overshoot continuing past the settle time is a short.
  while (r.state() == State::kCool && r.t - t0 < 100) {
    for (int z = 0; z < 4; ++z) r.in.zones[static_cast<std::size_t>(z)].temperature_c.value += 0.01;
    r.tick();
  }
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kSsrShort);
}

TEST(TimedFaults, VacuumTimeout) {
  Rig r;
  ASSERT_TRUE(r.drive_to(State::kVacuum));
  const double t0 = r.t - kTickPeriodS;
  r.in.chamber_pressure_kpa.value = -40;  // leak: never reaches -70
  ASSERT_TRUE(r.run_until_state(State::kFault, 30));
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kVacuumTimeout);
  EXPECT_NEAR(seen_after(r, t0), r.in.recipe.vacuum_timeout_s, 1.5 * kTickPeriodS);
  EXPECT_TRUE(outputs_are_safe(r.core.outputs()));
}

TEST(TimedFaults, PlatformStallOnRaiseAndLower) {
  Rig r;
  ASSERT_TRUE(r.drive_to(State::kRaise));
  const double t0 = r.t - kTickPeriodS;
  r.in.platform_bottom_limit = false;  // leaves the bottom, never reaches the top
  ASSERT_TRUE(r.run_until_state(State::kFault, 60));
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kPlatformStall);
  const double expected = platform_move_timeout_s(r.cfg, r.in.recipe.raise_speed_m_s);
  EXPECT_NEAR(expected, 1.5 * (0.2 / 0.05 + 0.05 / 0.5) + 3.0, 1e-12);
  EXPECT_NEAR(seen_after(r, t0), expected, 1.5 * kTickPeriodS);

  Rig l;
  ASSERT_TRUE(l.drive_to(State::kLower));
  const double t1 = l.t - kTickPeriodS;
  l.in.platform_top_limit = false;
  ASSERT_TRUE(l.run_until_state(State::kFault, 60));
  EXPECT_EQ(l.core.outputs().fault_cause, FaultCause::kPlatformStall);
  EXPECT_NEAR(seen_after(l, t1), platform_move_timeout_s(l.cfg, l.in.recipe.lower_speed_m_s), 1.5 * kTickPeriodS);
}

TEST(TimedFaults, HeatTimeoutAndVentTimeout) {
  Rig r;
  r.in.recipe.heat_end = HeatEnd::kSagBeam;
  r.in.recipe.heat_timeout_s = 30;
  start_heat(r);
  const double t0 = r.t - kTickPeriodS;
  r.in.sheet_temperature_c.value = 165;  // warm (no runaway), but the beam never breaks
  ASSERT_TRUE(r.run_until_state(State::kFault, 60));
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kHeatTimeout);
  EXPECT_NEAR(seen_after(r, t0), 30.0, 1.5 * kTickPeriodS);

  Rig v;
  ASSERT_TRUE(v.drive_to(State::kRelease));
  const double t1 = v.t - kTickPeriodS;  // pressure stays at -71 kPa: the vent is stuck
  ASSERT_TRUE(v.run_until_state(State::kFault, 60));
  EXPECT_EQ(v.core.outputs().fault_cause, FaultCause::kVentTimeout);
  EXPECT_NEAR(seen_after(v, t1), v.cfg.vent_timeout_s + v.in.recipe.blowoff_s, 1.5 * kTickPeriodS);
}

// The CT judged against the zone's own SSR, in the core: the mismatch must last
// current_fault_s (not one tick less), then latches with the zone.
TEST(TimedFaults, CtNoCurrentWithTheSsrOnIsBurnoutAfterTheFilterTime) {
  FirmwareConfig c = tf::fw::testing::rig_config();
  c.zones[1].has_current_sensor = true;
  Rig r(c);
  r.in.recipe.zone_percent = {0, 100, 0, 0};
  ASSERT_TRUE(r.drive_to(State::kHeat));
  double t_on = -1;
  for (int i = 0; i < 1000 && r.state() == State::kHeat; ++i) {
    const bool ssr = r.core.outputs().zone_ssr_on[1] && r.core.outputs().heater_contactor;
    r.in.zones[1].current_a = {0.0, true, r.t};  // open element: never any current
    if (ssr && t_on < 0) t_on = r.t;
    r.tick();
  }
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kHeaterBurnout);
  EXPECT_EQ(r.core.outputs().fault_zone, 1);
  EXPECT_NEAR(r.t - t_on, c.current_fault_s + 2 * kTickPeriodS, 2 * kTickPeriodS);
  EXPECT_TRUE(outputs_are_safe(r.core.outputs()));
}

TEST(TimedFaults, CtCurrentWithTheSsrOffIsAnSsrShortAndNominalCurrentIsNot) {
  FirmwareConfig c = tf::fw::testing::rig_config();
  for (auto& z : c.zones) z.has_current_sensor = true;
  Rig r(c);
  r.in.recipe.zone_percent = {50, 50, 50, 50};
  ASSERT_TRUE(r.drive_to(State::kHeat));
  const double nominal = c.zones[0].power_w / 230.0;
  // A healthy machine: current exactly when the SSR is on (as the previous tick commanded).
  for (int i = 0; i < 600; ++i) {
    for (int z = 0; z < 4; ++z)
      r.in.zones[static_cast<std::size_t>(z)].current_a = {r.core.outputs().zone_ssr_on[static_cast<std::size_t>(z)] ? nominal : 0.0,
                                                           true, r.t};
    r.tick();
  }
  ASSERT_EQ(r.state(), State::kHeat) << fault_name(r.core.outputs().fault_cause);
  // Zone 3's SSR welded: current whatever it is told.
  for (int i = 0; i < 600 && r.state() == State::kHeat; ++i) {
    for (int z = 0; z < 4; ++z)
      r.in.zones[static_cast<std::size_t>(z)].current_a = {
          z == 2 || r.core.outputs().zone_ssr_on[static_cast<std::size_t>(z)] ? nominal : 0.0, true, r.t};
    r.tick();
  }
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kSsrShort);
  EXPECT_EQ(r.core.outputs().fault_zone, 2);
  EXPECT_EQ(r.core.outputs().zone_ssr_short_bits, 1u << 2);
}

TEST(TimedFaults, ZoneNoRiseAfterItsWatchPeriodNotBefore) {
  FirmwareConfig c = tf::fw::testing::rig_config();
  c.zone_check_gain_time_s = 30;
  Rig r(c);
  r.in.recipe.zone_percent = {100, 0, 0, 0};
  r.in.recipe.heat_timeout_s = 600;
  ASSERT_TRUE(r.drive_to(State::kHeat));
  r.in.sheet_temperature_c.value = 30;
  // Zone 1 gains 9 °C in the period (< 10): a fault at 30 s, not at 29.
  const double t0 = r.t;
  while (r.state() == State::kHeat && r.t - t0 < 40) {
    r.in.zones[0].temperature_c.value = 25.0 + 9.0 * std::min(1.0, (r.t - t0) / 30.0);
    r.in.sheet_temperature_c.value = 30 + (r.t - t0) * 0.1;
    r.tick();
    if (r.t - t0 < 29.5) {
      ASSERT_EQ(r.state(), State::kHeat) << fault_name(r.core.outputs().fault_cause) << " at " << r.t - t0;
    }
  }
  EXPECT_EQ(r.core.outputs().fault_cause, FaultCause::kZoneNoRise);
  EXPECT_EQ(r.core.outputs().fault_zone, 0);
  EXPECT_NEAR(r.t - t0, 30.0, 0.1);
}
