#pragma once
// The hardware watchdog that bounds how long outputs can outlive a hung or killed controller.
// The control loop feeds it only while it is healthy; if feeding stops (a hang, a crash, a
// SIGKILL, an output write that keeps failing), the watchdog resets the board within its
// timeout, and the board's outputs drop to their de-energised (safe) state.
#include <memory>
#include <string>

#include "tf/hal/result.hpp"

namespace tf::hal {

class Watchdog {
 public:
  virtual ~Watchdog() = default;
  virtual Result<void> feed() = 0;
  // Clean shutdown after the outputs are safe: disarms (Linux: the magic close 'V'), so a
  // normal stop does not reset the board. Never called on an error path.
  virtual void disarm() = 0;
  virtual double timeout_s() const = 0;
};

// /dev/watchdog through the kernel watchdog API (linux/watchdog.h): opened (which arms it),
// WDIOC_SETTIMEOUT to timeout_s (the driver may round it: timeout_s() reports what it set),
// WDIOC_KEEPALIVE per feed. Errors name the device and what to check.
Result<std::unique_ptr<Watchdog>> open_linux_watchdog(const std::string& device, double timeout_s);

}  // namespace tf::hal
