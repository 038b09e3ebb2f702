#pragma once
// Staggered duty windows for N heater zones: each zone is on for duty × time base per window,
// placed so the zone power switched on at any instant never exceeds the configured peak.
// Windows are laid out in ticks ("slots"); a zone gets one contiguous run where one fits
// under the peak, otherwise the remaining slots under the peak. When the demand exceeds the
// peak, all duties shrink by one common factor until the layout fits (the peak wins over the
// duty) and plan() reports it. Fixed-size storage: no allocation.
#include <array>
#include <cstdint>

#include "tf/fw/firmware_config.hpp"

namespace tf::fw {

class HeaterScheduler {
 public:
  static constexpr int kMaxSlots = 512;
  explicit HeaterScheduler(const FirmwareConfig& cfg);
  // Plans the next window from the zone duties (0..1). Returns true if a zone was cut.
  bool plan(const std::array<double, kMaxZones>& duty);
  // Zone states in slot i of the current window.
  bool on(int zone, int slot) const { return (mask_[static_cast<std::size_t>(slot)] >> zone) & 1u; }
  std::uint32_t mask(int slot) const { return mask_[static_cast<std::size_t>(slot)]; }
  double load_w(int slot) const { return load_[static_cast<std::size_t>(slot)]; }
  int slots() const { return slots_; }
  // Duty actually granted per zone in the planned window.
  double granted(int zone) const { return granted_[static_cast<std::size_t>(zone)]; }

 private:
  // One layout attempt; true if some zone did not fit.
  bool layout(const std::array<double, kMaxZones>& duty);
  int zone_count_;
  int slots_;
  double peak_w_;
  std::array<double, kMaxZones> power_w_{};
  std::array<std::uint32_t, kMaxSlots> mask_{};
  std::array<double, kMaxSlots> load_{};
  std::array<double, kMaxZones> granted_{};
  std::array<int, kMaxZones> order_{};
};

}  // namespace tf::fw
