// The fixed-rate control loop (see controller_runtime.hpp).
#include "tf/fw/controller_runtime.hpp"

#include <chrono>

namespace tf::fw {

ControllerRuntime::ControllerRuntime(const FirmwareConfig& cfg, MachineIo& io, HostMailbox& mailbox,
                                     const hal::Clock& clock, std::size_t lateness_capacity)
    : core_(cfg), io_(io), mailbox_(mailbox), clock_(clock), lateness_capacity_(lateness_capacity) {
  lateness_.reserve(lateness_capacity_);
}

ControllerRuntime::~ControllerRuntime() { stop(); }

const Outputs& ControllerRuntime::tick_once() {
  const double now = clock_.now_s();
  io_.read_inputs(in_, now);
  mailbox_.collect(in_);
  if (self_heartbeat_) in_.heartbeat = static_cast<std::uint32_t>(ticks_);
  const Outputs& out = core_.tick(in_, now);
  const bool written = io_.write_outputs(out);
  const bool on_time = last_tick_s_ < 0.0 || now - last_tick_s_ <= watchdog_max_gap_s_;
  last_tick_s_ = now;
  if (watchdog_ && written && on_time && watchdog_->feed()) ++watchdog_feeds_;
  mailbox_.publish(out, in_, ticks_, watchdog_feeds_);
  ++ticks_;
  return out;
}

void ControllerRuntime::start(double period_s) {
  stop_ = false;
  thread_ = std::thread([this, period_s] { loop(period_s); });
}

void ControllerRuntime::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ControllerRuntime::loop(double period_s) {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period_s));
  auto next = clock::now();
  while (!stop_.load(std::memory_order_relaxed)) {
    std::this_thread::sleep_until(next);
    const auto started = clock::now();
    const double late = std::chrono::duration<double>(started - next).count();
    if (late > period_s) ++overruns_;
    if (lateness_.size() < lateness_capacity_) lateness_.push_back(late);
    tick_once();
    const double work = std::chrono::duration<double>(clock::now() - started).count();
    if (work > max_work_s_) max_work_s_ = work;
    next += period;
    // After a long stall keep the rate, do not burst to catch up.
    if (clock::now() - next > 10 * period) next = clock::now();
  }
}

TickStats ControllerRuntime::stats() const {
  TickStats s;
  s.ticks = ticks_;
  s.overruns = overruns_;
  s.lateness_s = lateness_;
  s.max_tick_work_s = max_work_s_;
  return s;
}

}  // namespace tf::fw
