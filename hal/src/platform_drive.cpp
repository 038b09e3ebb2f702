// Platform drive profile (Delta VFD-EL communication map) and driver.
#include <cstdio>

#include "tf/hal/devices/platform_drive.hpp"

namespace tf::hal {
namespace {

constexpr std::string_view kDelta = "Delta VFD-EL user manual, ch. 4 Pr.09 communication protocol, 2000h/2100h map";
// The command-word and status-word bit values: the 2101h bit layout was read in Delta's
// VFD-ED manual (its 2119h table); that VFD-EL uses the same layout and the 2000h command
// bits are from memory of the map, not re-read from the VFD-EL text.
constexpr std::string_view kDeltaVerify =
    "Delta VFD-EL/ED manuals, Pr.09 communication; bit values not re-read for the VFD-EL: verify on the drive";
using RT = RegisterTable;
using RA = RegisterAccess;

PlatformDriveProfile make_delta() {
  PlatformDriveProfile p;
  p.id = "delta_vfd_el";
  p.display_name = "Delta VFD-EL";
  p.command_word = {"command_word", RT::kHoldingRegister, 0x2000, 1.0, false, "", RA::kReadWrite, kDelta, false, true};
  p.frequency_reference = {"frequency_reference", RT::kHoldingRegister, 0x2001, 0.01, false, "Hz", RA::kReadWrite, kDelta, false, true};
  p.fault_reset = {"fault_reset", RT::kHoldingRegister, 0x2002, 1.0, false, "", RA::kReadWrite, kDelta, false, true};
  p.fault_code = {"fault_code", RT::kHoldingRegister, 0x2100, 1.0, false, "", RA::kRead, kDelta, false, true};
  p.status_word = {"status_word", RT::kHoldingRegister, 0x2101, 1.0, false, "", RA::kRead, kDelta, false, true};
  p.output_frequency = {"output_frequency", RT::kHoldingRegister, 0x2103, 0.01, false, "Hz", RA::kRead, kDelta, false, true};
  p.output_current = {"output_current", RT::kHoldingRegister, 0x2104, 0.1, false, "A", RA::kRead, kDelta, false, true};  // "AXX.X"
  // 2000h bits 1–0: 01 stop, 10 run; bits 5–4: 01 forward, 10 reverse. 2002h bit 1: reset.
  p.cmd_stop = 0x0001;
  p.cmd_run_forward = 0x0012;
  p.cmd_run_reverse = 0x0022;
  p.fault_reset_value = 0x0002;
  // 2101h bits 1–0: 00 stopped, 01 stopping, 10 standby, 11 running; bits 4–3: 11 reverse.
  p.running_mask = 0x0003;
  p.running_value = 0x0003;
  p.direction_mask = 0x0018;
  p.reverse_value = 0x0018;
  p.command_values_source = kDeltaVerify;
  p.command_values_verify = true;
  p.max_frequency_hz = 50.0;
  return p;
}

std::string hex4(std::uint16_t a) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04X", a);
  return b;
}

}  // namespace

std::vector<const RegisterSpec*> PlatformDriveProfile::rows() const {
  return {&command_word, &frequency_reference, &fault_reset, &status_word, &fault_code, &output_frequency, &output_current};
}
std::vector<RegisterSpec*> PlatformDriveProfile::rows() {
  return {&command_word, &frequency_reference, &fault_reset, &status_word, &fault_code, &output_frequency, &output_current};
}

const PlatformDriveProfile& delta_vfd_el_profile() {
  static const PlatformDriveProfile p = make_delta();
  return p;
}
const PlatformDriveProfile* find_platform_drive_profile(std::string_view id) {
  if (id == delta_vfd_el_profile().id) return &delta_vfd_el_profile();
  return nullptr;
}

PlatformDrive::PlatformDrive(ModbusClient& bus, int unit_id, PlatformDriveProfile profile, std::string name)
    : bus_(&bus), unit_id_(unit_id), profile_(std::move(profile)), name_(std::move(name)) {}

std::string PlatformDrive::what(const RegisterSpec& spec) const {
  return std::string(profile_.display_name) + " " + name_ + " " + std::string(spec.name) + " (" + hex4(spec.address) + ")";
}

Result<std::uint16_t> PlatformDrive::read_raw(const RegisterSpec& spec) {
  if (!spec.present) return std::uint16_t{0};
  if (spec.table == RegisterTable::kInputRegister) return bus_->read_input_register(unit_id_, spec.address, what(spec));
  if (spec.table == RegisterTable::kHoldingRegister) return bus_->read_holding_register(unit_id_, spec.address, what(spec));
  return make_error(HalError::Code::kInvalidConfig, what(spec) + ": must be a register");
}

Result<void> PlatformDrive::write_raw(const RegisterSpec& spec, std::uint16_t raw) {
  if (spec.table != RegisterTable::kHoldingRegister) {
    return make_error(HalError::Code::kInvalidConfig, what(spec) + ": must be a holding register to be written");
  }
  return bus_->write_register(unit_id_, spec.address, raw, what(spec));
}

Result<void> PlatformDrive::set_frequency_hz(double frequency_hz) {
  if (!(frequency_hz >= 0.0) || frequency_hz > profile_.max_frequency_hz) {
    return make_error(HalError::Code::kInvalidArgument,
                      what(profile_.frequency_reference) + ": " + std::to_string(frequency_hz) +
                          " Hz is outside 0…" + std::to_string(profile_.max_frequency_hz) + " Hz");
  }
  auto raw = encode(profile_.frequency_reference, frequency_hz);
  if (!raw) return make_error(raw.error().code, what(profile_.frequency_reference) + ": " + raw.error().message);
  return write_raw(profile_.frequency_reference, *raw);
}

Result<void> PlatformDrive::run(DriveDirection direction) {
  return write_raw(profile_.command_word,
                   direction == DriveDirection::kForward ? profile_.cmd_run_forward : profile_.cmd_run_reverse);
}

Result<void> PlatformDrive::stop() { return write_raw(profile_.command_word, profile_.cmd_stop); }

Result<void> PlatformDrive::reset_fault() { return write_raw(profile_.fault_reset, profile_.fault_reset_value); }

Result<DriveStatus> PlatformDrive::read_status() {
  DriveStatus s;
  auto st = read_raw(profile_.status_word);
  if (!st) return st.error();
  auto fc = read_raw(profile_.fault_code);
  if (!fc) return fc.error();
  auto f = read_raw(profile_.output_frequency);
  if (!f) return f.error();
  auto c = read_raw(profile_.output_current);
  if (!c) return c.error();
  s.raw_status = *st;
  s.running = (*st & profile_.running_mask) == profile_.running_value;
  s.direction = (*st & profile_.direction_mask) == profile_.reverse_value && profile_.direction_mask != 0
                    ? DriveDirection::kReverse
                    : DriveDirection::kForward;
  s.fault_code = static_cast<std::uint16_t>(*fc & 0x00FF);  // high byte: warning code on newer Delta drives
  s.faulted = s.fault_code != 0;
  s.output_frequency_hz = decode(profile_.output_frequency, *f);
  s.output_current_a = decode(profile_.output_current, *c);
  return s;
}

}  // namespace tf::hal
