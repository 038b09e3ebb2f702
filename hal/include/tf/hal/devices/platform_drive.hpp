#pragma once
// The platform (mold table) drive: a VFD or servo amplifier on Modbus with a command word, a
// frequency reference and a status word. Profile: Delta VFD-EL/E family (their common
// 2000h/2100h communication map). Every address and command value can be overridden from
// the config file for another family.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tf/hal/modbus_client.hpp"
#include "tf/hal/register_spec.hpp"

namespace tf::hal {

enum class DriveDirection { kForward, kReverse };  // forward = platform up (wiring decides)

struct PlatformDriveProfile {
  std::string_view id;            // "delta_vfd_el"
  std::string_view display_name;  // "Delta VFD-EL"
  RegisterSpec command_word;         // written with the values below
  RegisterSpec frequency_reference;  // Hz
  RegisterSpec fault_reset;          // written with fault_reset_value (may equal command_word)
  RegisterSpec status_word;
  RegisterSpec fault_code;  // 0 = no fault
  RegisterSpec output_frequency;  // Hz
  RegisterSpec output_current;    // A
  // command_word values
  std::uint16_t cmd_stop = 0;
  std::uint16_t cmd_run_forward = 0;
  std::uint16_t cmd_run_reverse = 0;
  std::uint16_t fault_reset_value = 0;
  // status_word decoding: running = (status & running_mask) == running_value;
  // reverse = (status & direction_mask) == reverse_value
  std::uint16_t running_mask = 0;
  std::uint16_t running_value = 0;
  std::uint16_t direction_mask = 0;
  std::uint16_t reverse_value = 0;
  std::string_view command_values_source;
  bool command_values_verify = false;
  double max_frequency_hz = 50.0;  // references above this are refused (config overrides)

  std::vector<const RegisterSpec*> rows() const;
  std::vector<RegisterSpec*> rows();
};

const PlatformDriveProfile& delta_vfd_el_profile();
const PlatformDriveProfile* find_platform_drive_profile(std::string_view id);

struct DriveStatus {
  std::uint16_t raw_status = 0;
  bool running = false;
  DriveDirection direction = DriveDirection::kForward;
  bool faulted = false;
  std::uint16_t fault_code = 0;
  double output_frequency_hz = 0;
  double output_current_a = 0;
};

// Not thread-safe: call from the bus's poller thread.
class PlatformDrive {
 public:
  PlatformDrive(ModbusClient& bus, int unit_id, PlatformDriveProfile profile, std::string name);

  // 0 … max_frequency_hz; kInvalidArgument outside (nothing is written then).
  Result<void> set_frequency_hz(double frequency_hz);
  Result<void> run(DriveDirection direction);
  Result<void> stop();
  Result<void> reset_fault();
  Result<DriveStatus> read_status();

  const PlatformDriveProfile& profile() const { return profile_; }
  const std::string& name() const { return name_; }

 private:
  std::string what(const RegisterSpec& spec) const;
  Result<std::uint16_t> read_raw(const RegisterSpec& spec);
  Result<void> write_raw(const RegisterSpec& spec, std::uint16_t raw);

  ModbusClient* bus_;
  int unit_id_;
  PlatformDriveProfile profile_;
  std::string name_;
};

}  // namespace tf::hal
