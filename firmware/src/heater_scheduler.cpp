// Staggered heater duty windows under a peak power limit (see heater_scheduler.hpp).
#include "tf/fw/heater_scheduler.hpp"

#include <algorithm>
#include <cmath>

namespace tf::fw {

namespace {
constexpr double kEpsW = 1e-6;
}

HeaterScheduler::HeaterScheduler(const FirmwareConfig& cfg)
    : zone_count_(cfg.zone_count),
      slots_(std::clamp(static_cast<int>(std::lround(cfg.heater_time_base_s / kTickPeriodS)), 1, kMaxSlots)),
      peak_w_(cfg.heater_peak_power_w) {
  for (int z = 0; z < zone_count_; ++z) {
    power_w_[static_cast<std::size_t>(z)] = cfg.zones[static_cast<std::size_t>(z)].power_w;
    order_[static_cast<std::size_t>(z)] = z;
  }
  // Largest zones first: they are the hardest to fit.
  std::stable_sort(order_.begin(), order_.begin() + zone_count_,
                   [this](int a, int b) { return power_w_[static_cast<std::size_t>(a)] > power_w_[static_cast<std::size_t>(b)]; });
}

bool HeaterScheduler::plan(const std::array<double, kMaxZones>& duty) {
  // When the zones ask for more than the peak allows, every zone gives up the same share
  // (rather than the last zones getting nothing): start from peak / demand and shrink until
  // the layout fits. Bounded: at most 16 layouts.
  double demand_w = 0.0;
  for (int z = 0; z < zone_count_; ++z)
    demand_w += std::clamp(duty[static_cast<std::size_t>(z)], 0.0, 1.0) * power_w_[static_cast<std::size_t>(z)];
  double scale = demand_w > peak_w_ ? peak_w_ / demand_w : 1.0;
  std::array<double, kMaxZones> scaled{};
  bool cut = true;
  for (int attempt = 0; attempt < 16 && cut; ++attempt) {
    if (attempt > 0) scale *= 0.93;
    for (int z = 0; z < zone_count_; ++z)
      scaled[static_cast<std::size_t>(z)] = scale * std::clamp(duty[static_cast<std::size_t>(z)], 0.0, 1.0);
    cut = layout(scaled);
  }
  return cut || scale < 1.0;
}

bool HeaterScheduler::layout(const std::array<double, kMaxZones>& duty) {
  mask_.fill(0u);
  load_.fill(0.0);
  granted_.fill(0.0);
  bool cut = false;
  int next_start = 0;  // each zone's run starts where the previous one ended: the stagger
  for (int k = 0; k < zone_count_; ++k) {
    const int z = order_[static_cast<std::size_t>(k)];
    const double p = power_w_[static_cast<std::size_t>(z)];
    const double d = std::clamp(duty[static_cast<std::size_t>(z)], 0.0, 1.0);
    const int n = static_cast<int>(std::lround(d * slots_));
    if (n == 0) continue;
    auto fits = [&](int slot) { return load_[static_cast<std::size_t>(slot)] + p <= peak_w_ + kEpsW; };
    auto take = [&](int slot) {
      mask_[static_cast<std::size_t>(slot)] |= (1u << z);
      load_[static_cast<std::size_t>(slot)] += p;
    };
    // 1. One contiguous (circular) run of n slots, searched from next_start.
    int found = -1;
    for (int tried = 0; tried < slots_ && found < 0;) {
      const int s = (next_start + tried) % slots_;
      int j = 0;
      while (j < n && fits((s + j) % slots_)) ++j;
      if (j == n) {
        found = s;
      } else {
        tried += j + 1;  // no run can start before the failing slot
      }
    }
    int taken = 0;
    if (found >= 0) {
      for (int j = 0; j < n; ++j) take((found + j) % slots_);
      taken = n;
      next_start = (found + n) % slots_;
    } else {
      // 2. Any slots still under the peak, in order from next_start.
      for (int j = 0; j < slots_ && taken < n; ++j) {
        const int s = (next_start + j) % slots_;
        if (fits(s)) {
          take(s);
          ++taken;
        }
      }
      if (taken < n) cut = true;
    }
    granted_[static_cast<std::size_t>(z)] = static_cast<double>(taken) / slots_;
  }
  return cut;
}

}  // namespace tf::fw
