// /dev/watchdog through the kernel's watchdog API (see watchdog.hpp).
#include <fcntl.h>
#include <linux/watchdog.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "tf/hal/watchdog.hpp"

namespace tf::hal {
namespace {

class LinuxWatchdog final : public Watchdog {
 public:
  LinuxWatchdog(int fd, std::string device, double timeout_s) : fd_(fd), device_(std::move(device)), timeout_s_(timeout_s) {}
  ~LinuxWatchdog() override {
    // Not disarmed: closing without the magic character leaves the watchdog running (with
    // the kernel's nowayout it could not be stopped anyway), so the board still resets.
    if (fd_ >= 0) ::close(fd_);
  }
  Result<void> feed() override {
    if (::ioctl(fd_, WDIOC_KEEPALIVE, 0) != 0)
      return make_error(HalError::Code::kIo, device_ + ": WDIOC_KEEPALIVE failed: " + std::strerror(errno));
    return ok();
  }
  void disarm() override {
    if (fd_ < 0) return;
    (void)!::write(fd_, "V", 1);  // magic close: a deliberate stop, not a hang
    ::close(fd_);
    fd_ = -1;
  }
  double timeout_s() const override { return timeout_s_; }

 private:
  int fd_;
  std::string device_;
  double timeout_s_;
};

}  // namespace

Result<std::unique_ptr<Watchdog>> open_linux_watchdog(const std::string& device, double timeout_s) {
  const int fd = ::open(device.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0)
    return make_error(HalError::Code::kIo, device + ": cannot open the watchdog: " + std::strerror(errno) +
                                               " (is the driver loaded, e.g. bcm2835_wdt, and is the process root or in its group?)");
  int t = static_cast<int>(std::lround(timeout_s));
  if (t < 1) t = 1;
  if (::ioctl(fd, WDIOC_SETTIMEOUT, &t) != 0) {
    // Some drivers have a fixed timeout; read what it is.
    if (::ioctl(fd, WDIOC_GETTIMEOUT, &t) != 0) t = static_cast<int>(std::lround(timeout_s));
  }
  return std::unique_ptr<Watchdog>(new LinuxWatchdog(fd, device, t));
}

}  // namespace tf::hal
