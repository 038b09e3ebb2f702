// Plant physics against closed forms and independent integrations.
#include <gtest/gtest.h>

#include <cmath>

#include "tf/hil/error.hpp"
#include "tf/hil/plant.hpp"

using tf::hil::Plant;
using tf::hil::PlantInputs;
using tf::hil::PlantParams;

namespace {

void run(Plant& plant, const PlantInputs& in, double seconds, double dt = 0.001) {
  const int n = static_cast<int>(std::lround(seconds / dt));
  for (int i = 0; i < n; ++i) plant.step(in, dt);
}

}  // namespace

TEST(Plant, ElementFollowsFirstOrderLag) {
  PlantParams p;
  Plant plant(p);
  auto in = plant.make_inputs();
  in.heater_contactor = true;
  in.zone_drive[1] = 1.0;
  in.zone_drive[2] = 0.5;
  const double tau = p.element_time_constant_s;
  for (double t_end : {0.5 * tau, tau, 3.0 * tau}) {
    Plant fresh(p);
    run(fresh, in, t_end);
    const double full = p.ambient_c + (p.element_max_c - p.ambient_c) * (1.0 - std::exp(-t_end / tau));
    const double half = p.ambient_c + 0.5 * (p.element_max_c - p.ambient_c) * (1.0 - std::exp(-t_end / tau));
    EXPECT_NEAR(fresh.state().element_c[1], full, 1e-6) << t_end;
    EXPECT_NEAR(fresh.state().element_c[2], half, 1e-6) << t_end;
    EXPECT_NEAR(fresh.state().element_c[0], p.ambient_c, 1e-9);
    EXPECT_NEAR(fresh.state().zone_current_a[1], p.element_power_w / p.supply_voltage_v, 1e-12);
  }
}

TEST(Plant, NoHeatWithoutContactor) {
  Plant plant;
  auto in = plant.make_inputs();
  in.zone_drive.assign(in.zone_drive.size(), 1.0);
  run(plant, in, 10.0, 0.01);
  for (double t : plant.state().element_c) EXPECT_DOUBLE_EQ(t, plant.params().ambient_c);
}

TEST(Plant, SheetCoolsWithConvectionTimeConstant) {
  // No radiation (emissivity 0): a uniform sheet loses 2 h A (T - T_amb) from both faces, so
  // T - T_amb decays with tau = rho c d / (2 h); conduction between equal zones cancels.
  PlantParams p;
  p.sheet_emissivity = 0.0;
  Plant plant(p);
  for (auto& t : const_cast<std::vector<double>&>(plant.state().sheet_zone_c)) t = 125.0;
  auto in = plant.make_inputs();
  in.cooling_fan = true;
  const double tau = p.sheet_density_kg_m3 * p.sheet_specific_heat_j_kg_k * p.sheet_thickness_m /
                     (2.0 * p.convection_fan_w_m2_k);
  run(plant, in, tau, 0.001);
  EXPECT_NEAR(plant.state().sheet_mean_c, p.ambient_c + 100.0 * std::exp(-1.0), 0.02);
}

TEST(Plant, SheetHeatsSoftensAndBreaksSagBeam) {
  PlantParams p;
  Plant plant(p);
  plant.set_sheet_clamped(true);
  auto in = plant.make_inputs();
  in.heater_contactor = true;
  in.zone_drive.assign(in.zone_drive.size(), 1.0);
  double t = 0.0, t_soft = -1.0, t_beam = -1.0;
  double last_sag = 0.0;
  while (t < 600.0 && t_beam < 0) {
    const double mean_before = plant.state().sheet_mean_c;
    plant.step(in, 0.01);
    t += 0.01;
    const double sag = plant.state().sag_m;
    if (mean_before < p.softening_c) {
      EXPECT_LE(sag, 1e-6);
    }
    EXPECT_GE(sag, last_sag);
    last_sag = sag;
    if (t_soft < 0 && plant.state().sheet_mean_c > p.softening_c) t_soft = t;
    if (plant.readings().sag_beam_broken) t_beam = t;
  }
  ASSERT_GT(t_soft, 0.0);
  ASSERT_GT(t_beam, t_soft);
  EXPECT_GE(plant.state().sag_m, p.sag_beam_distance_m);
  EXPECT_NEAR(plant.readings().ir_sheet_c, plant.state().sheet_mean_c, 1e-12);
  // Outer zones see one neighbour element, the inner two: the inner sheet is hotter.
  EXPECT_GT(plant.state().sheet_zone_c[1], plant.state().sheet_zone_c[0]);
  // A new sheet on the clamp starts cold and flat.
  plant.set_sheet_clamped(false);
  plant.set_sheet_clamped(true);
  EXPECT_DOUBLE_EQ(plant.state().sag_m, 0.0);
  EXPECT_FALSE(plant.readings().sag_beam_broken);
}

TEST(Plant, SagGrowsAtItsRateAboveSoftening) {
  PlantParams p;
  p.sheet_emissivity = 0.0;
  p.convection_w_m2_k = 0.0;  // the sheet holds its temperature
  Plant plant(p);
  for (auto& t : const_cast<std::vector<double>&>(plant.state().sheet_zone_c)) t = p.softening_c + 20.0;
  auto in = plant.make_inputs();
  run(plant, in, 10.0, 0.01);
  EXPECT_NEAR(plant.state().sag_m, p.sag_rate_m_per_s_per_k * 20.0 * 10.0, 1e-9);
}

TEST(Plant, NoisyIrReadingScattersAroundTheMean) {
  PlantParams p;
  p.ir_noise_sd_c = 2.0;
  Plant plant(p);
  auto in = plant.make_inputs();
  double sum = 0, sum2 = 0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    plant.step(in, 0.001);
    const double e = plant.readings().ir_sheet_c - plant.state().sheet_mean_c;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.15);
  EXPECT_NEAR(std::sqrt(sum2 / n), 2.0, 0.15);
}

TEST(Plant, ChamberPumpDownIsExponentialWithVOverSPlusC) {
  PlantParams p;
  p.tank_volume_m3 = 0.0;
  Plant plant(p);
  auto in = plant.make_inputs();
  in.vacuum_pump = true;
  in.vacuum_valve = true;
  const double s = p.pump_speed_m3_s, c = p.leak_conductance_m3_s;
  const double tau = p.chamber_volume_m3 / (s + c);
  const double p_eq = (s * p.pump_ultimate_pa + c * p.atmosphere_pa) / (s + c);
  double t = 0;
  for (double t_end : {0.5 * tau, tau, 2.0 * tau, 4.0 * tau}) {
    run(plant, in, t_end - t);
    t = t_end;
    const double t_now = plant.state().time_s;  // whole steps: within half a step of t_end
    const double expected = p_eq + (p.atmosphere_pa - p_eq) * std::exp(-t_now / tau);
    EXPECT_NEAR(plant.state().chamber_pa, expected, 1e-6 * std::abs(p.atmosphere_pa - p_eq)) << t_end;
  }
  EXPECT_NEAR(plant.readings().chamber_gauge_kpa, (plant.state().chamber_pa - p.atmosphere_pa) / 1000.0, 1e-12);
  // Pump off, valve closed: only the leak, back to atmosphere with tau = V / C.
  in.vacuum_pump = in.vacuum_valve = false;
  const double p0 = plant.state().chamber_pa;
  const double t0 = plant.state().time_s;
  const double tau_leak = p.chamber_volume_m3 / c;
  run(plant, in, 0.2 * tau_leak, 0.01);
  const double elapsed = plant.state().time_s - t0;
  EXPECT_NEAR(plant.state().chamber_pa, p.atmosphere_pa + (p0 - p.atmosphere_pa) * std::exp(-elapsed / tau_leak), 1e-4);
}

TEST(Plant, TankEqualisesByMassBalance) {
  PlantParams p;
  p.leak_conductance_m3_s = 0.0;
  Plant plant(p);
  auto in = plant.make_inputs();
  in.vacuum_pump = true;  // valve closed: the pump evacuates the tank
  run(plant, in, 60.0, 0.01);
  const double pt = plant.state().tank_pa;
  EXPECT_LT(pt, 0.5 * p.atmosphere_pa);
  EXPECT_NEAR(plant.state().chamber_pa, p.atmosphere_pa, 1e-6);
  in.vacuum_pump = false;
  in.tank_valve = true;
  run(plant, in, 5.0, 0.001);
  const double expected =
      (p.chamber_volume_m3 * p.atmosphere_pa + p.tank_volume_m3 * pt) / (p.chamber_volume_m3 + p.tank_volume_m3);
  EXPECT_NEAR(plant.state().chamber_pa, expected, 1.0);
  EXPECT_NEAR(plant.state().tank_pa, expected, 1.0);
}

TEST(Plant, CoupledVacuumMatchesIndependentRk4) {
  PlantParams p;
  p.tank_valve_conductance_m3_s = 0.0005;  // slow enough that both nodes move
  Plant plant(p);
  auto in = plant.make_inputs();
  in.vacuum_pump = true;
  in.tank_valve = true;
  in.vent_valve = false;
  // Independent RK4 of the same ODE (pump on the tank, the tank valve to the chamber, leak).
  auto f = [&](double pc, double pt, double& dpc, double& dpt) {
    const double ct = p.tank_valve_conductance_m3_s, cl = p.leak_conductance_m3_s;
    dpc = (ct * (pt - pc) + cl * (p.atmosphere_pa - pc)) / p.chamber_volume_m3;
    dpt = (ct * (pc - pt) - p.pump_speed_m3_s * (pt - p.pump_ultimate_pa)) / p.tank_volume_m3;
  };
  double pc = p.atmosphere_pa, pt = p.atmosphere_pa;
  const double h = 0.001;
  for (int i = 0; i < 30000; ++i) {
    double k1c, k1t, k2c, k2t, k3c, k3t, k4c, k4t;
    f(pc, pt, k1c, k1t);
    f(pc + 0.5 * h * k1c, pt + 0.5 * h * k1t, k2c, k2t);
    f(pc + 0.5 * h * k2c, pt + 0.5 * h * k2t, k3c, k3t);
    f(pc + h * k3c, pt + h * k3t, k4c, k4t);
    pc += h / 6 * (k1c + 2 * k2c + 2 * k3c + k4c);
    pt += h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t);
  }
  run(plant, in, 30.0, 0.05);  // large steps: the exact solution does not care
  EXPECT_NEAR(plant.state().chamber_pa, pc, 0.05);
  EXPECT_NEAR(plant.state().tank_pa, pt, 0.05);
}

TEST(Plant, PlatformReachesTopLimitAfterDistanceOverSpeedPlusLag) {
  PlantParams p;
  p.platform_max_accel_m_s2 = 100.0;  // lag-limited only
  Plant plant(p);
  auto in = plant.make_inputs();
  in.drive_run = true;
  in.drive_up = true;
  in.drive_speed_command_m_s = 0.05;
  const double d = p.platform_travel_m - p.limit_switch_band_m;
  const double tau = p.platform_speed_time_constant_s;
  // x(t) = v (t - tau (1 - exp(-t/tau))); for t >> tau that is v (t - tau): D/v + tau.
  double lo = 0, hi = 100;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (mid - tau * (1 - std::exp(-mid / tau))) * 0.05 < d ? lo = mid : hi = mid;
  }
  EXPECT_NEAR(lo, d / 0.05 + tau, 1e-6);
  double t = 0;
  EXPECT_TRUE(plant.readings().bottom_limit);
  while (!plant.readings().top_limit && t < 100) {
    plant.step(in, 0.001);
    t += 0.001;
  }
  EXPECT_NEAR(t, lo, 0.0015);
  EXPECT_FALSE(plant.readings().bottom_limit);
  run(plant, in, 2.0);
  EXPECT_DOUBLE_EQ(plant.state().platform_position_m, p.platform_travel_m);  // hard stop
  EXPECT_DOUBLE_EQ(plant.state().platform_speed_m_s, 0.0);
}

TEST(Plant, PlatformAccelerationLimited) {
  PlantParams p;
  p.platform_speed_time_constant_s = 1e-4;  // acceleration-limited only
  p.platform_max_accel_m_s2 = 0.1;
  Plant plant(p);
  auto in = plant.make_inputs();
  in.drive_run = true;
  in.drive_speed_command_m_s = 0.1;
  run(plant, in, 0.5);
  EXPECT_NEAR(plant.state().platform_speed_m_s, 0.05, 1e-9);
  EXPECT_NEAR(plant.state().platform_position_m, 0.5 * 0.1 * 0.25, 1e-9);
  Plant plant2(p);
  double t = 0;
  while (!plant2.readings().top_limit && t < 100) {
    plant2.step(in, 0.001);
    t += 0.001;
  }
  const double d = p.platform_travel_m - p.limit_switch_band_m;
  EXPECT_NEAR(t, d / 0.1 + 0.1 / (2 * 0.1), 0.002);
  // Down again to the bottom limit.
  in.drive_up = false;
  while (!plant2.readings().bottom_limit && t < 200) {
    plant2.step(in, 0.001);
    t += 0.001;
  }
  EXPECT_TRUE(plant2.readings().bottom_limit);
  EXPECT_LT(plant2.state().platform_speed_m_s, 0.0);
}

TEST(Plant, RejectsBadParametersAndSteps) {
  PlantParams p;
  p.zones = 0;
  try {
    Plant bad(p);
    FAIL() << "zones = 0 accepted";
  } catch (const tf::hil::HilError& e) {
    EXPECT_NE(std::string(e.what()).find("zones"), std::string::npos);
  }
  Plant plant;
  auto in = plant.make_inputs();
  EXPECT_THROW(plant.step(in, 0.0), tf::hil::HilError);
  EXPECT_THROW(plant.step(in, std::nan("")), tf::hil::HilError);
  in.zone_drive.pop_back();
  EXPECT_THROW(plant.step(in, 0.001), tf::hil::HilError);
}
