#pragma once
// The fixed-rate loop: read inputs → take host commands → core tick → write outputs →
// publish status. Runs in its own thread at kTickRateHz (100 Hz) on a steady clock, or one
// tick at a time under a test's clock. Records how late each tick started (jitter).
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "tf/fw/control_core.hpp"
#include "tf/fw/host_mailbox.hpp"
#include "tf/fw/machine_io.hpp"
#include "tf/hal/clock.hpp"
#include "tf/hal/watchdog.hpp"

namespace tf::fw {

struct TickStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;     // ticks that started more than one period late
  std::vector<double> lateness_s; // per tick (up to the recorder's capacity), for benchmarks
  double max_tick_work_s = 0.0;   // longest read+tick+write
};

class ControllerRuntime {
 public:
  ControllerRuntime(const FirmwareConfig& cfg, MachineIo& io, HostMailbox& mailbox, const hal::Clock& clock,
                    std::size_t lateness_capacity = 0);
  ~ControllerRuntime();
  const Outputs& tick_once();       // one tick now (tests, --demo-cycle)
  // The tick thread: one tick every period_s of wall time (kTickPeriodS; a simulation run
  // faster than real time passes kTickPeriodS / speed with a clock that runs at that speed).
  void start(double period_s = kTickPeriodS);
  void stop();
  TickStats stats() const;          // call after stop() for a consistent copy
  const ControlCore& core() const { return core_; }
  // The host heartbeat is fed by the runtime itself (standalone / demo without a host).
  void set_self_heartbeat(bool on) { self_heartbeat_ = on; }
  // The hardware watchdog, fed after a tick only while the loop is healthy: the outputs were
  // written, and this tick came at most max_gap_s after the previous one (a loop that stalls
  // or keeps failing its writes lets the watchdog reset the board). Before start().
  void set_watchdog(hal::Watchdog* wd, double max_gap_s = 10 * kTickPeriodS) {
    watchdog_ = wd;
    watchdog_max_gap_s_ = max_gap_s;
  }
  std::uint64_t watchdog_feeds() const { return watchdog_feeds_; }

 private:
  void loop(double period_s);
  ControlCore core_;
  MachineIo& io_;
  HostMailbox& mailbox_;
  const hal::Clock& clock_;
  Inputs in_{};
  std::uint64_t ticks_ = 0;
  std::uint64_t overruns_ = 0;
  double max_work_s_ = 0.0;
  std::vector<double> lateness_;
  std::size_t lateness_capacity_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> self_heartbeat_{false};
  hal::Watchdog* watchdog_ = nullptr;
  double watchdog_max_gap_s_ = 0.1;
  double last_tick_s_ = -1.0;
  std::uint64_t watchdog_feeds_ = 0;
  std::thread thread_;
};

}  // namespace tf::fw
