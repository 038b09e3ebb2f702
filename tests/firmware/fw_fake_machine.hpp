#pragma once
// A MachineIo standing for a machine at rest: switches as set by the test, every field
// device answering with fixed values stamped "now". It records every output write.
#include <atomic>
#include <mutex>

#include "tf/fw/machine_io.hpp"

namespace tf::fw::testing {

class FakeMachine final : public MachineIo {
 public:
  void read_inputs(Inputs& in, double now_s) override {
    std::lock_guard lock(m);
    in.estop_ok = estop_ok;
    in.guard_closed = true;
    in.sheet_clamped = clamped;
    in.platform_bottom_limit = true;
    in.platform_top_limit = false;
    for (auto& z : in.zones) z.temperature_c = {25.0, true, now_s};
    in.sheet_temperature_c = {25.0, true, now_s};
    in.chamber_pressure_kpa = {0.0, true, now_s};
    in.drive_speed_m_s = {0.0, true, now_s};
    in.drive_updated_s = now_s;
  }
  bool write_outputs(const Outputs& out) override {
    std::lock_guard lock(m);
    last = out;
    ++writes;
    if (!outputs_are_safe(out)) ever_unsafe = true;
    return true;
  }
  std::mutex m;
  bool clamped = false;
  bool estop_ok = true;
  Outputs last{};
  long writes = 0;
  bool ever_unsafe = false;
};

}  // namespace tf::fw::testing
