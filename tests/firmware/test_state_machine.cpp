// Every state transition of the form cycle, driven through the core's inputs.
#include <gtest/gtest.h>

#include "tf/hal/controller_register_map.hpp"

#include "fw_rig.hpp"

using namespace tf::fw;
namespace hal = tf::hal;
using tf::fw::testing::Rig;

TEST(StateMachine, IdleToReadyNeedsClampGuardAndPlatformDown) {
  Rig r;
  EXPECT_EQ(r.tick().state, State::kIdle);
  r.in.sheet_clamped = true;
  r.in.guard_closed = false;
  EXPECT_EQ(r.tick().state, State::kIdle);
  r.in.guard_closed = true;
  r.in.platform_bottom_limit = false;
  EXPECT_EQ(r.tick().state, State::kIdle);
  r.in.platform_bottom_limit = true;
  EXPECT_EQ(r.tick().state, State::kReady);
  r.in.sheet_clamped = false;
  EXPECT_EQ(r.tick().state, State::kIdle);
}

TEST(StateMachine, StartOnlyFromReady) {
  Rig r;
  r.tick();
  EXPECT_EQ(r.command(Command::kStart).state, State::kIdle);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kNotReady);
  r.in.sheet_clamped = true;
  r.tick();
  EXPECT_EQ(r.command(Command::kStart).state, State::kHeat);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kOk);
}

TEST(StateMachine, RecipeAboveMaterialOrMachineLimitIsRefused) {
  Rig r;
  r.in.sheet_clamped = true;
  r.tick();
  r.in.recipe.material = Material::kPetg;  // cap 160 °C
  r.in.recipe.sheet_target_c = 170;
  EXPECT_EQ(r.command(Command::kStart).state, State::kReady);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kAboveMaterialLimit);
  r.in.recipe.material = Material::kCustom;
  r.in.recipe.sheet_target_c = 230;  // machine limit 220
  EXPECT_EQ(r.command(Command::kStart).state, State::kReady);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kAboveMachineLimit);
  r.in.recipe.sheet_target_c = 200;
  r.in.recipe.raise_speed_m_s = 0.5;  // machine max 0.2
  EXPECT_EQ(r.command(Command::kStart).state, State::kReady);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kSpeedOutOfRange);
  r.in.recipe.raise_speed_m_s = 0.05;
  r.in.recipe.zone_percent[1] = 120;
  EXPECT_EQ(r.command(Command::kStart).state, State::kReady);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kZonePercentOutOfRange);
  r.in.recipe.zone_percent[1] = 40;
  r.in.recipe.vacuum_target_kpa = -99;  // below the pump's -95
  EXPECT_EQ(r.command(Command::kStart).state, State::kReady);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kVacuumOutOfRange);
  r.in.recipe.vacuum_target_kpa = -70;
  EXPECT_EQ(r.command(Command::kStart).state, State::kHeat);
}

TEST(StateMachine, FullCycleInOrderWithTheRightActuators) {
  Rig r;
  r.in.sheet_clamped = true;
  r.tick();
  ASSERT_EQ(r.state(), State::kReady);
  const Outputs& h = r.command(Command::kStart);
  ASSERT_EQ(h.state, State::kHeat);
  EXPECT_TRUE(h.heater_contactor);
  EXPECT_TRUE(h.vacuum_pump);  // charging the tank while heating
  EXPECT_FALSE(h.vacuum_valve);
  EXPECT_TRUE(h.vent_valve);
  // Heat ends on the IR temperature (recipe default), not before.
  r.in.sheet_temperature_c.value = 159.0;
  r.run_for(1.0);
  EXPECT_EQ(r.state(), State::kHeat);
  r.in.sheet_temperature_c.value = 160.0;
  EXPECT_EQ(r.tick().state, State::kSoak);
  // Soak lasts soak_s with the heaters on.
  const double soak_start = r.t;
  ASSERT_TRUE(r.run_until_state(State::kRaise, 5));
  EXPECT_NEAR(r.t - soak_start, r.in.recipe.soak_s, 2 * kTickPeriodS);
  EXPECT_FALSE(r.core.outputs().heater_contactor);
  // Raise: acceleration-limited ramp to the recipe speed.
  r.in.platform_bottom_limit = false;
  const double accel = r.cfg.platform_accel_m_s2;
  double prev = r.core.outputs().platform_speed_m_s;
  for (int i = 0; i < 20; ++i) {
    const double v = r.tick().platform_speed_m_s;
    EXPECT_LE(v - prev, accel * kTickPeriodS + 1e-12);
    prev = v;
  }
  r.run_for(1.0);
  EXPECT_DOUBLE_EQ(r.core.outputs().platform_speed_m_s, r.in.recipe.raise_speed_m_s);
  EXPECT_TRUE(r.core.outputs().platform_run);
  r.in.platform_top_limit = true;
  const Outputs& v = r.tick();
  EXPECT_EQ(v.state, State::kVacuum);
  EXPECT_EQ(v.platform_speed_m_s, 0.0);
  EXPECT_TRUE(v.vacuum_pump && v.vacuum_valve && v.tank_valve);
  EXPECT_FALSE(v.vent_valve);
  // Vacuum: hold vacuum_hold_s after the target is reached.
  r.run_for(0.5);
  EXPECT_EQ(r.state(), State::kVacuum);
  r.in.chamber_pressure_kpa.value = -71;
  const double reached = r.t;
  ASSERT_TRUE(r.run_until_state(State::kCool, 5));
  EXPECT_NEAR(r.t - reached, r.in.recipe.vacuum_hold_s, 2 * kTickPeriodS);
  EXPECT_TRUE(r.core.outputs().cooling_fan && r.core.outputs().vacuum_pump);
  ASSERT_TRUE(r.run_until_state(State::kRelease, 5));
  const Outputs& rel = r.core.outputs();
  EXPECT_TRUE(rel.vent_valve && rel.blowoff_valve);
  EXPECT_FALSE(rel.vacuum_pump || rel.vacuum_valve || rel.tank_valve);
  // Release waits for atmosphere.
  r.run_for(2.0);
  EXPECT_EQ(r.state(), State::kRelease);
  EXPECT_FALSE(r.core.outputs().blowoff_valve);  // blow-off lasted 0.5 s
  r.in.chamber_pressure_kpa.value = -1;
  ASSERT_TRUE(r.run_until_state(State::kLower, 1));
  r.in.platform_top_limit = false;
  r.run_for(1.0);
  EXPECT_DOUBLE_EQ(r.core.outputs().platform_speed_m_s, -r.in.recipe.lower_speed_m_s);
  r.in.platform_bottom_limit = true;
  const Outputs& d = r.tick();
  EXPECT_EQ(d.state, State::kDone);
  EXPECT_EQ(d.cycle_count, 1u);
  EXPECT_TRUE(outputs_are_safe(d));
  // Done stays until the part is taken out; then Idle, and it never restarts by itself.
  r.run_for(1.0);
  EXPECT_EQ(r.state(), State::kDone);
  r.in.sheet_clamped = false;
  EXPECT_EQ(r.tick().state, State::kIdle);
}

TEST(StateMachine, HeatEndsOnSagBeam) {
  Rig r;
  r.in.recipe.heat_end = HeatEnd::kSagBeam;
  r.in.sheet_clamped = true;
  r.tick();
  r.command(Command::kStart);
  r.in.sheet_temperature_c.value = 170;  // above target: ignored by a sag-beam recipe
  r.run_for(1.0);
  EXPECT_EQ(r.state(), State::kHeat);
  r.in.sag_beam_broken = true;
  EXPECT_EQ(r.tick().state, State::kSoak);
}

TEST(StateMachine, HeatEndsOnTime) {
  Rig r;
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 3.0;
  r.in.sheet_clamped = true;
  r.tick();
  r.command(Command::kStart);
  const double t0 = r.t - kTickPeriodS;
  r.in.sheet_temperature_c.value = 170;
  ASSERT_TRUE(r.run_until_state(State::kSoak, 5));
  EXPECT_NEAR(r.t - kTickPeriodS - t0, 3.0, 1.5 * kTickPeriodS);
}

TEST(StateMachine, AFormedSheetIsNeverFormedAgain) {
  Rig r;
  ASSERT_TRUE(r.drive_to(State::kDone));
  EXPECT_EQ(r.core.outputs().sheet_status, hal::kSheetFormed);
  EXPECT_EQ(r.command(Command::kReset).state, State::kIdle);
  // The formed sheet is still clamped, guard closed, platform down: not Ready, and a start
  // is refused with the reason.
  r.run_for(1.0);
  EXPECT_EQ(r.state(), State::kIdle);
  const auto starts = r.core.outputs().start_request_count;
  EXPECT_EQ(r.command(Command::kStart).state, State::kIdle);
  EXPECT_EQ(r.core.outputs().last_recipe_check, RecipeCheck::kSheetFormed);
  EXPECT_EQ(r.core.outputs().start_request_count, starts + 1);
  // Clamp opened and closed on a fresh sheet: Ready again.
  r.in.sheet_clamped = false;
  r.tick();
  EXPECT_EQ(r.core.outputs().sheet_status, hal::kSheetNone);
  r.in.sheet_clamped = true;
  EXPECT_EQ(r.tick().state, State::kReady);
  EXPECT_EQ(r.core.outputs().sheet_status, hal::kSheetFresh);
  r.run_for(1.0);
  EXPECT_EQ(r.state(), State::kReady);  // and no restart by itself
}

TEST(StateMachine, SheetLoadedCommandConfirmsAFreshSheetAfterDone) {
  Rig r;
  ASSERT_TRUE(r.drive_to(State::kDone));
  EXPECT_EQ(r.command(Command::kSheetLoaded).state, State::kIdle);
  EXPECT_EQ(r.tick().state, State::kReady);
  EXPECT_EQ(r.command(Command::kStart).state, State::kHeat);
}

TEST(StateMachine, AnAbortAfterTheRaiseAlsoNeedsAFreshSheet) {
  Rig r;
  ASSERT_TRUE(r.drive_to(State::kVacuum));
  r.command(Command::kAbort);
  EXPECT_EQ(r.command(Command::kReset).state, State::kIdle);
  r.in.platform_top_limit = false;
  r.in.platform_bottom_limit = true;
  r.run_for(0.5);
  EXPECT_EQ(r.state(), State::kIdle);
  EXPECT_EQ(r.core.outputs().sheet_status, hal::kSheetFormed);
  // An abort during the heat leaves the sheet unformed: Ready again after reset.
  Rig h;
  ASSERT_TRUE(h.drive_to(State::kHeat));
  h.command(Command::kAbort);
  h.command(Command::kReset);
  EXPECT_EQ(h.tick().state, State::kReady);
}

TEST(StateMachine, EveryRefusedStartIsCountedWithItsReason) {
  Rig r;
  r.tick();
  EXPECT_EQ(r.command(Command::kStart).last_recipe_check, RecipeCheck::kNotReady);  // Idle: no sheet
  EXPECT_EQ(r.core.outputs().start_request_count, 1);
  r.in.sheet_clamped = true;
  r.tick();
  r.in.recipe.material = Material::kPetg;  // cap 160 °C, target 160: ok; 170: refused
  r.in.recipe.sheet_target_c = 170;
  EXPECT_EQ(r.command(Command::kStart).last_recipe_check, RecipeCheck::kAboveMaterialLimit);
  EXPECT_EQ(r.core.outputs().start_request_count, 2);
  EXPECT_EQ(r.state(), State::kReady);
  r.in.recipe.sheet_target_c = 150;
  EXPECT_EQ(r.command(Command::kStart).state, State::kHeat);
  EXPECT_EQ(r.command(Command::kStart).last_recipe_check, RecipeCheck::kNotReady);  // already running
  EXPECT_EQ(r.core.outputs().start_request_count, 4);
  EXPECT_EQ(r.state(), State::kHeat);
}

TEST(StateMachine, AbortFromEveryCycleStateIsSafeAndNeedsReset) {
  for (State s : {State::kHeat, State::kSoak, State::kRaise, State::kVacuum, State::kCool, State::kRelease,
                  State::kLower}) {
    Rig r;
    ASSERT_TRUE(r.drive_to(s)) << state_name(s);
    const Outputs& o = r.command(Command::kAbort);
    EXPECT_EQ(o.state, State::kAborted) << state_name(s);
    EXPECT_TRUE(outputs_are_safe(o)) << state_name(s);
    EXPECT_EQ(o.fault_cause, FaultCause::kNone);
    r.run_for(1.0);
    EXPECT_EQ(r.state(), State::kAborted);
    // Reset returns to Idle (and on to Ready when the sheet is still clamped): never a restart.
    const State after = r.command(Command::kReset).state;
    EXPECT_TRUE(after == State::kIdle || after == State::kReady) << state_name(s);
    r.run_for(1.0);
    EXPECT_FALSE(is_cycle_state(r.state()));
  }
}

TEST(StateMachine, ClosedLoopHoldsDutyBelowFullNearTarget) {
  Rig r;
  r.in.recipe.heater_mode = HeaterMode::kClosedLoopSheet;
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 30;
  r.in.recipe.zone_percent = {100, 100, 100, 100};
  r.in.sheet_clamped = true;
  r.tick();
  r.in.sheet_temperature_c.value = 60;  // far below: full output (capped by the peak)
  r.command(Command::kStart);
  r.run_for(0.1);
  EXPECT_NEAR(r.core.outputs().zone_duty[0] + r.core.outputs().zone_duty[1] + r.core.outputs().zone_duty[2] +
                  r.core.outputs().zone_duty[3],
              2.0, 0.15);  // 2500 W peak, 1000 W zones: two zones on at a time
  for (int z = 0; z < 4; ++z) EXPECT_GT(r.core.outputs().zone_duty[static_cast<std::size_t>(z)], 0.4);  // shared fairly
  r.in.sheet_temperature_c.value = 175;  // above target: output falls to zero at the next window
  r.run_for(2.1);
  EXPECT_EQ(r.core.outputs().zone_duty[0], 0.0);
  EXPECT_FALSE(r.core.outputs().zone_ssr_on[0]);
}
