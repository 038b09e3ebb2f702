// libgpiod 1.6 (v1 API) backends for DigitalInput / DigitalOutput. Active-low is handed to
// the kernel (GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW), so read/write see logical values.
#include <gpiod.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "tf/hal/digital_line.hpp"

namespace tf::hal {
namespace {

std::string describe(const GpioLineSpec& s) {
  return "GPIO " + s.chip + " line " + std::to_string(s.offset) + (s.active_low ? " (active-low)" : "");
}

// Opens the chip and gets the line: kNotFound naming the chip or the line when absent.
Result<std::pair<gpiod_chip*, gpiod_line*>> open_line(const GpioLineSpec& spec) {
  if (spec.chip.empty()) {
    return make_error(HalError::Code::kInvalidConfig, describe(spec) + ": no chip named");
  }
  errno = 0;
  gpiod_chip* chip = gpiod_chip_open_lookup(spec.chip.c_str());
  if (!chip) {
    const int e = errno;
    const bool absent = e == ENOENT || e == ENODEV || e == 0 || e == ENOTTY;
    return make_error(absent ? HalError::Code::kNotFound : HalError::Code::kIo,
                      "GPIO chip '" + spec.chip + "' " + (absent ? "not found" : "cannot be opened") + " (" +
                          std::strerror(e ? e : ENOENT) + "); `gpiodetect` lists the chips there are");
  }
  gpiod_line* line = gpiod_chip_get_line(chip, spec.offset);
  if (!line) {
    const unsigned n = gpiod_chip_num_lines(chip);
    gpiod_chip_close(chip);
    return make_error(HalError::Code::kNotFound, "GPIO chip '" + spec.chip + "' has no line " +
                                                     std::to_string(spec.offset) + " (it has " + std::to_string(n) +
                                                     " lines, offsets 0…" + std::to_string(n ? n - 1 : 0) + ")");
  }
  return std::pair{chip, line};
}

int flags_of(const GpioLineSpec& s) { return s.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0; }

}  // namespace

struct GpiodInput::Impl {
  GpioLineSpec spec;
  gpiod_chip* chip = nullptr;
  gpiod_line* line = nullptr;
  ~Impl() {
    if (chip) gpiod_chip_close(chip);  // releases the line
  }
};

Result<std::unique_ptr<GpiodInput>> GpiodInput::open(const GpioLineSpec& spec) {
  auto l = open_line(spec);
  if (!l) return l.error();
  std::unique_ptr<GpiodInput> in(new GpiodInput());
  in->impl_ = std::make_unique<Impl>();
  in->impl_->spec = spec;
  in->impl_->chip = l->first;
  in->impl_->line = l->second;
  if (gpiod_line_request_input_flags(l->second, spec.consumer.c_str(), flags_of(spec)) != 0) {
    const int e = errno;
    return make_error(HalError::Code::kIo, describe(spec) + ": cannot request as input (" + std::strerror(e) +
                                               "); `gpioinfo " + spec.chip + "` shows who holds it");
  }
  return in;
}

GpiodInput::~GpiodInput() = default;

Result<bool> GpiodInput::read() {
  const int v = gpiod_line_get_value(impl_->line);
  if (v < 0) {
    return make_error(HalError::Code::kIo, describe(impl_->spec) + ": read failed (" + std::strerror(errno) + ")");
  }
  return v != 0;
}

struct GpiodOutput::Impl {
  GpioLineSpec spec;
  gpiod_chip* chip = nullptr;
  gpiod_line* line = nullptr;
  ~Impl() {
    if (chip) gpiod_chip_close(chip);
  }
};

Result<std::unique_ptr<GpiodOutput>> GpiodOutput::open(const GpioLineSpec& spec, bool initial_on) {
  auto l = open_line(spec);
  if (!l) return l.error();
  std::unique_ptr<GpiodOutput> out(new GpiodOutput());
  out->impl_ = std::make_unique<Impl>();
  out->impl_->spec = spec;
  out->impl_->chip = l->first;
  out->impl_->line = l->second;
  if (gpiod_line_request_output_flags(l->second, spec.consumer.c_str(), flags_of(spec), initial_on ? 1 : 0) != 0) {
    const int e = errno;
    return make_error(HalError::Code::kIo, describe(spec) + ": cannot request as output (" + std::strerror(e) +
                                               "); `gpioinfo " + spec.chip + "` shows who holds it");
  }
  return out;
}

GpiodOutput::~GpiodOutput() = default;

Result<void> GpiodOutput::write(bool on) {
  if (gpiod_line_set_value(impl_->line, on ? 1 : 0) != 0) {
    return make_error(HalError::Code::kIo, describe(impl_->spec) + ": write failed (" + std::strerror(errno) + ")");
  }
  return ok();
}

}  // namespace tf::hal
