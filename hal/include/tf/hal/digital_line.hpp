#pragma once
// Digital inputs and outputs with LOGICAL values: true means "switch closed / actuator on"
// as the machine signal is named (estop true = e-stop pressed). Active-low wiring is the
// backend's business.
#include <memory>
#include <string>

#include "tf/hal/result.hpp"

namespace tf::hal {

class DigitalInput {
 public:
  virtual ~DigitalInput() = default;
  virtual Result<bool> read() = 0;
};

class DigitalOutput {
 public:
  virtual ~DigitalOutput() = default;
  virtual Result<void> write(bool on) = 0;
};

// Where a GPIO line is: chip by name ("gpiochip0"), by path ("/dev/gpiochip0") or by
// label; the line offset on that chip; active_low inverts the electrical level.
struct GpioLineSpec {
  std::string chip;
  unsigned offset = 0;
  bool active_low = false;
  std::string consumer = "thermoform";  // label shown by gpioinfo
};

// libgpiod 1.6 backends. The line is requested at open() (kNotFound naming the chip or line
// when it is not there, kIo when it is busy); it is released on destruction.
class GpiodInput final : public DigitalInput {
 public:
  static Result<std::unique_ptr<GpiodInput>> open(const GpioLineSpec& spec);
  ~GpiodInput() override;
  Result<bool> read() override;

 private:
  GpiodInput() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class GpiodOutput final : public DigitalOutput {
 public:
  // initial_on: the logical level driven as soon as the line is requested (off for every
  // actuator: a controller that starts must not switch anything on).
  static Result<std::unique_ptr<GpiodOutput>> open(const GpioLineSpec& spec, bool initial_on = false);
  ~GpiodOutput() override;
  Result<void> write(bool on) override;

 private:
  GpiodOutput() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tf::hal
