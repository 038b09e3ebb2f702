#pragma once
// Heater-zone temperature controller on Modbus (RTU as a rule). Profiles: Omron E5CC in
// 2-byte mode, Autonics TK. The profile is one table; the driver only follows it.
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "tf/hal/modbus_client.hpp"
#include "tf/hal/register_spec.hpp"

namespace tf::hal {

// How writes are done on this family.
enum class TemperatureWriteProtocol {
  kOmronOperationCommands,  // E5CC: "communications writing ON" (FC 06 0000h = 0001h) before any
                            // write, then "RAM write mode" (0401h) so frequent SP changes spare the EEPROM;
                            // run/stop via the operation command 0100h / 0101h
  kPlain,                   // Autonics TK: FC 06 to the SV register, run/stop on coil 0
};

// Bit positions in the status word; -1 where the family does not report the item.
struct TemperatureStatusBits {
  int heater_burnout = -1;
  int ssr_short = -1;  // HS alarm: current with the output off
  int input_error = -1;
  int ad_error = -1;
  int heater_overcurrent = -1;
  int output_on = -1;
  int alarm1 = -1;
  int alarm2 = -1;
  int alarm3 = -1;
  int manual_mode = -1;
  int autotuning = -1;
};

struct TemperatureControllerProfile {
  std::string_view id;            // config name: "omron_e5cc", "autonics_tk"
  std::string_view display_name;  // "Omron E5CC", used in error messages
  RegisterSpec pv;
  RegisterSpec status;
  RegisterSpec sp_read;
  RegisterSpec sp_write;
  RegisterSpec mv_heating;
  RegisterSpec heater_current;
  RegisterSpec decimal_point;      // present: temperatures are raw / 10^value (TK); else pv.scale is used
  RegisterSpec run_stop;           // a coil (TK: 1 = stop) ; not present on E5CC (operation command)
  RegisterSpec operation_command;  // E5CC: holding 0000h, FC 06 only
  TemperatureStatusBits bits;
  TemperatureWriteProtocol protocol = TemperatureWriteProtocol::kPlain;

  // Every register row, in one list (docs, mocks and the config's overrides walk this).
  std::vector<const RegisterSpec*> rows() const;
  std::vector<RegisterSpec*> rows();
};

// Operation command words of the E5CC (FC 06 to operation_command), from H175 §5.
namespace e5cc_command {
inline constexpr std::uint16_t kCommunicationsWritingOn = 0x0001;
inline constexpr std::uint16_t kCommunicationsWritingOff = 0x0000;
inline constexpr std::uint16_t kRun = 0x0100;
inline constexpr std::uint16_t kStop = 0x0101;
inline constexpr std::uint16_t kRamWriteMode = 0x0401;
inline constexpr std::uint16_t kBackupMode = 0x0400;
inline constexpr std::uint16_t kSaveRam = 0x0500;
inline constexpr std::uint16_t kCancelAlarmLatches = 0x0C0F;
}  // namespace e5cc_command

const TemperatureControllerProfile& omron_e5cc_profile();  // 2-byte mode, 1 decimal (PV 03E8h = 100.0 °C)
const TemperatureControllerProfile& autonics_tk_profile();
// The built-in profiles and lookup by id (nullptr when unknown).
std::array<const TemperatureControllerProfile*, 2> temperature_controller_profiles();
const TemperatureControllerProfile* find_temperature_controller_profile(std::string_view id);

struct TemperatureStatus {
  std::uint16_t raw = 0;
  bool heater_burnout = false;
  bool ssr_short = false;
  bool input_error = false;
  bool ad_error = false;
  bool heater_overcurrent = false;
  bool output_on = false;
  bool alarm1 = false, alarm2 = false, alarm3 = false;
  bool manual_mode = false;
  bool autotuning = false;
  // Any of the heater or sensor faults above (not the plain alarms).
  bool any_fault() const { return heater_burnout || ssr_short || input_error || ad_error || heater_overcurrent; }
};
TemperatureStatus decode_temperature_status(const TemperatureStatusBits& bits, std::uint16_t raw);

struct TemperatureReading {
  double pv_c = 0;
  double setpoint_c = 0;
  double mv_percent = 0;
  double heater_current_a = 0;  // 0 when the family/profile has no CT input
  TemperatureStatus status;
};

// Not thread-safe (it uses the bus's client): call from the bus's poller thread.
class TemperatureController {
 public:
  // name: the config's device name ("zone1"), used in error messages.
  TemperatureController(ModbusClient& bus, int unit_id, TemperatureControllerProfile profile, std::string name);

  // Puts the controller in the state writes need (E5CC: communications writing ON, RAM write
  // mode) and reads the decimal point where the family has one. Called by the first write
  // and by read_all() when needed; call it again after the device was power-cycled.
  Result<void> prepare();

  Result<double> read_pv_c();
  Result<double> read_setpoint_c();
  Result<double> read_mv_percent();
  Result<double> read_heater_current_a();
  Result<TemperatureStatus> read_status();
  Result<TemperatureReading> read_all();

  Result<void> write_setpoint_c(double setpoint_c);
  Result<void> set_running(bool run);

  const TemperatureControllerProfile& profile() const { return profile_; }
  const std::string& name() const { return name_; }
  int unit_id() const { return unit_id_; }

 private:
  Result<double> read_temperature(const RegisterSpec& spec);
  Result<double> read_scaled(const RegisterSpec& spec);
  Result<std::uint16_t> read_raw(const RegisterSpec& spec);
  Result<void> write_raw(const RegisterSpec& spec, std::uint16_t raw);
  std::string what(const RegisterSpec& spec) const;
  double temperature_scale() const;

  ModbusClient* bus_;
  int unit_id_;
  TemperatureControllerProfile profile_;
  std::string name_;
  bool prepared_ = false;
  int decimals_ = -1;  // from the decimal_point register, -1 = not read yet / not present
};

}  // namespace tf::hal
