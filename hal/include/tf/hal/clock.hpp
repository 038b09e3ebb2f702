#pragma once
// Time source for everything that times out or runs at a fixed rate. Code under test gets a
// ManualClock so that tests advance time instead of sleeping.
#include <atomic>
#include <chrono>

namespace tf::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  // Seconds since an arbitrary epoch fixed for the clock's lifetime; never goes backwards.
  virtual double now_s() const = 0;
};

// std::chrono::steady_clock, zero at construction.
class SteadyClock final : public Clock {
 public:
  SteadyClock() : start_(std::chrono::steady_clock::now()) {}
  double now_s() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

// A clock that only moves when told to. Thread-safe: a test thread may advance it while a
// poller thread reads it.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(double start_s = 0.0) : now_(start_s) {}
  double now_s() const override { return now_.load(std::memory_order_acquire); }
  void advance(double dt_s) {
    double cur = now_.load(std::memory_order_relaxed);
    while (!now_.compare_exchange_weak(cur, cur + (dt_s > 0 ? dt_s : 0.0), std::memory_order_acq_rel)) {
    }
  }
  // Sets the time; a value earlier than now is ignored (the clock never goes backwards).
  void set(double t_s) {
    double cur = now_.load(std::memory_order_relaxed);
    while (t_s > cur && !now_.compare_exchange_weak(cur, t_s, std::memory_order_acq_rel)) {
    }
  }

 private:
  std::atomic<double> now_;
};

}  // namespace tf::hal
