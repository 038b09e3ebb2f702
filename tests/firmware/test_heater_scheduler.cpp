// Staggered heater windows: the power switched on at once never exceeds the peak, over many
// windows of random duties and zone powers; duties are granted exactly when they fit.
#include <gtest/gtest.h>

#include <random>

#include "fw_rig.hpp"
#include "tf/fw/heater_scheduler.hpp"

using namespace tf::fw;

TEST(HeaterScheduler, NeverAbovePeakOverManyRandomWindows) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int cut_windows = 0;
  for (int trial = 0; trial < 300; ++trial) {
    FirmwareConfig c;
    c.zone_count = 1 + static_cast<int>(u(rng) * kMaxZones) % kMaxZones;
    double total = 0.0, biggest = 0.0;
    for (int z = 0; z < c.zone_count; ++z) {
      c.zones[static_cast<std::size_t>(z)].power_w = 200 + 1800 * u(rng);
      total += c.zones[static_cast<std::size_t>(z)].power_w;
      biggest = std::max(biggest, c.zones[static_cast<std::size_t>(z)].power_w);
    }
    c.heater_peak_power_w = std::max(biggest, total * (0.2 + 0.8 * u(rng)));
    HeaterScheduler hs(c);
    for (int w = 0; w < 20; ++w) {
      std::array<double, kMaxZones> duty{};
      for (int z = 0; z < c.zone_count; ++z) duty[static_cast<std::size_t>(z)] = u(rng) < 0.2 ? 1.0 : u(rng);
      const bool cut = hs.plan(duty);
      cut_windows += cut;
      double demand = 0.0;
      for (int z = 0; z < c.zone_count; ++z) demand += duty[static_cast<std::size_t>(z)] * c.zones[static_cast<std::size_t>(z)].power_w;
      for (int s = 0; s < hs.slots(); ++s) {
        double on_w = 0.0;  // recomputed from the zone masks, independently of load_w()
        for (int z = 0; z < c.zone_count; ++z)
          if (hs.on(z, s)) on_w += c.zones[static_cast<std::size_t>(z)].power_w;
        ASSERT_LE(on_w, c.heater_peak_power_w + 1e-6) << "trial " << trial << " slot " << s;
      }
      for (int z = 0; z < c.zone_count; ++z) {
        int n = 0;
        for (int s = 0; s < hs.slots(); ++s) n += hs.on(z, s);
        EXPECT_DOUBLE_EQ(hs.granted(z), static_cast<double>(n) / hs.slots());
        if (!cut) {
          EXPECT_NEAR(hs.granted(z), duty[static_cast<std::size_t>(z)], 0.5 / hs.slots() + 1e-12);
        }
      }
      if (demand > c.heater_peak_power_w) {
        EXPECT_TRUE(cut);
      }
    }
  }
  EXPECT_GT(cut_windows, 0);  // the random cases do exercise the limit
}

TEST(HeaterScheduler, EqualZonesWithinPeakGetTheirExactDutyStaggered) {
  FirmwareConfig c;
  c.zone_count = 7;  // Formech 686: 7 zones
  for (int z = 0; z < 7; ++z) c.zones[static_cast<std::size_t>(z)].power_w = 1000;
  c.heater_peak_power_w = 3000;  // three zones on at once out of seven
  HeaterScheduler hs(c);
  std::array<double, kMaxZones> duty{};
  for (int z = 0; z < 7; ++z) duty[static_cast<std::size_t>(z)] = 0.4;  // 2.8 zones' worth
  EXPECT_FALSE(hs.plan(duty));
  int max_on = 0;
  for (int s = 0; s < hs.slots(); ++s) max_on = std::max(max_on, __builtin_popcount(hs.mask(s)));
  EXPECT_EQ(max_on, 3);
  for (int z = 0; z < 7; ++z) EXPECT_DOUBLE_EQ(hs.granted(z), 0.4);
  // Unstaggered (all windows starting together) would have drawn 7000 W.
}

TEST(HeaterScheduler, CoreSwitchedPowerStaysUnderPeakThroughAHeatPhase) {
  tf::fw::testing::Rig r;
  r.in.recipe.zone_percent = {90, 70, 70, 90};  // 3200 W asked, 2500 W peak
  r.in.recipe.heat_end = HeatEnd::kTime;
  r.in.recipe.heat_time_s = 100;
  r.in.recipe.heat_timeout_s = 200;
  r.in.sheet_clamped = true;
  r.tick();
  r.command(Command::kStart);
  std::array<int, 4> on_ticks{};
  int ticks = 0;
  const double t0 = r.t;
  while (r.t - t0 < 40) {
    r.in.sheet_temperature_c.value = 25 + 2.0 * (r.t - t0);
    const Outputs& o = r.tick();
    ASSERT_EQ(o.state, State::kHeat);
    double w = 0;
    for (int z = 0; z < 4; ++z) {
      if (o.zone_ssr_on[static_cast<std::size_t>(z)]) {
        w += 1000;
        ++on_ticks[static_cast<std::size_t>(z)];
      }
    }
    EXPECT_LE(w, r.cfg.heater_peak_power_w);
    EXPECT_DOUBLE_EQ(w, o.heat_power_w);
    EXPECT_TRUE(o.heater_power_limited);
    ++ticks;
  }
  // Each zone's share of on-time keeps the recipe's profile (outer zones hotter).
  EXPECT_GT(on_ticks[0], on_ticks[1]);
  EXPECT_GT(on_ticks[3], on_ticks[2]);
  EXPECT_GT(on_ticks[0] + on_ticks[1] + on_ticks[2] + on_ticks[3], ticks * 3 / 2);
}
