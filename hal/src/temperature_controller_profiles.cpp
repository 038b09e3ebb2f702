// The temperature-controller profile tables. Sources: /work/shared/notes/field-devices.md,
// which quotes the manuals named in each row. Rows marked verify came from indirect sources.
#include "tf/hal/devices/temperature_controller.hpp"

namespace tf::hal {
namespace {

constexpr std::string_view kH175 = "Omron H175 E5[]C Communications Manual, Modbus variable area (2-byte mode)";
constexpr std::string_view kH175Op = "Omron H175 E5[]C Communications Manual, Modbus operation commands (FC 06 to 0000h)";
constexpr std::string_view kH175Sp = "E5[]N setting-area table and H175's address pattern (SP 2103h): verify on the device";
constexpr std::string_view kTk = "Autonics TK Communication Manual MCT-TKC1-V2.0-EN";
constexpr std::string_view kTkSv = "Autonics MCT-TKC1 FC 06 example (holding 40001 = 0000h): verify on the device";

using RT = RegisterTable;
using RA = RegisterAccess;

TemperatureControllerProfile make_e5cc() {
  TemperatureControllerProfile p;
  p.id = "omron_e5cc";
  p.display_name = "Omron E5CC";
  // Temperatures: 1 decimal (the manual's frame 2000h -> 03E8h = 100.0 °C); a config
  // override of pv/sp scale handles input types shown without decimals.
  p.pv = {"pv", RT::kHoldingRegister, 0x2000, 0.1, true, "degC", RA::kRead, kH175, false, true};
  p.status = {"status", RT::kHoldingRegister, 0x2001, 1.0, false, "", RA::kRead, kH175, false, true};
  p.sp_read = {"sp_read", RT::kHoldingRegister, 0x2002, 0.1, true, "degC", RA::kRead, kH175, false, true};
  p.heater_current = {"heater_current", RT::kHoldingRegister, 0x2003, 0.1, false, "A", RA::kRead, kH175, false, true};
  p.mv_heating = {"mv_heating", RT::kHoldingRegister, 0x2004, 0.1, true, "percent", RA::kRead, kH175, false, true};
  p.sp_write = {"sp_write", RT::kHoldingRegister, 0x2103, 0.1, true, "degC", RA::kReadWrite, kH175Sp, true, true};
  p.decimal_point = {"decimal_point", RT::kHoldingRegister, 0, 1.0, false, "", RA::kRead, "", false, false};
  p.run_stop = {"run_stop", RT::kCoil, 0, 1.0, false, "", RA::kWrite, "", false, false};
  p.operation_command = {"operation_command", RT::kHoldingRegister, 0x0000, 1.0, false, "", RA::kWrite, kH175Op, false, true};
  p.bits.heater_overcurrent = 0;
  p.bits.ad_error = 2;
  p.bits.ssr_short = 3;
  p.bits.input_error = 6;
  p.bits.output_on = 8;
  p.bits.heater_burnout = 10;
  p.bits.alarm1 = 12;
  p.bits.alarm2 = 13;
  p.bits.alarm3 = 14;
  p.protocol = TemperatureWriteProtocol::kOmronOperationCommands;
  return p;
}

TemperatureControllerProfile make_tk() {
  TemperatureControllerProfile p;
  p.id = "autonics_tk";
  p.display_name = "Autonics TK";
  // Temperatures are raw / 10^decimal_point (0–3); their own scale stays 1.
  p.run_stop = {"run_stop", RT::kCoil, 0x0000, 1.0, false, "", RA::kReadWrite, kTk, false, true};  // 1 = stop
  p.pv = {"pv", RT::kInputRegister, 0x03E8, 1.0, true, "degC", RA::kRead, kTk, false, true};
  p.decimal_point = {"decimal_point", RT::kInputRegister, 0x03E9, 1.0, false, "", RA::kRead, kTk, false, true};
  p.sp_read = {"sp_read", RT::kInputRegister, 0x03EB, 1.0, true, "degC", RA::kRead, kTk, false, true};
  p.mv_heating = {"mv_heating", RT::kInputRegister, 0x03EC, 0.1, false, "percent", RA::kRead, kTk, false, true};
  p.status = {"status", RT::kInputRegister, 0x03EE, 1.0, false, "", RA::kRead, kTk, false, true};
  p.heater_current = {"heater_current", RT::kInputRegister, 0x03EF, 0.1, false, "A", RA::kRead, kTk, false, true};
  p.sp_write = {"sp_write", RT::kHoldingRegister, 0x0000, 1.0, true, "degC", RA::kReadWrite, kTkSv, true, true};
  p.operation_command = {"operation_command", RT::kHoldingRegister, 0, 1.0, false, "", RA::kWrite, "", false, false};
  p.bits.output_on = 3;
  p.bits.autotuning = 5;
  p.bits.alarm1 = 9;
  p.bits.alarm2 = 10;
  p.bits.manual_mode = 11;
  p.protocol = TemperatureWriteProtocol::kPlain;
  return p;
}

}  // namespace

std::vector<const RegisterSpec*> TemperatureControllerProfile::rows() const {
  return {&pv, &status, &sp_read, &sp_write, &mv_heating, &heater_current, &decimal_point, &run_stop, &operation_command};
}
std::vector<RegisterSpec*> TemperatureControllerProfile::rows() {
  return {&pv, &status, &sp_read, &sp_write, &mv_heating, &heater_current, &decimal_point, &run_stop, &operation_command};
}

const TemperatureControllerProfile& omron_e5cc_profile() {
  static const TemperatureControllerProfile p = make_e5cc();
  return p;
}
const TemperatureControllerProfile& autonics_tk_profile() {
  static const TemperatureControllerProfile p = make_tk();
  return p;
}
std::array<const TemperatureControllerProfile*, 2> temperature_controller_profiles() {
  return {&omron_e5cc_profile(), &autonics_tk_profile()};
}
const TemperatureControllerProfile* find_temperature_controller_profile(std::string_view id) {
  for (const auto* p : temperature_controller_profiles())
    if (p->id == id) return p;
  return nullptr;
}

TemperatureStatus decode_temperature_status(const TemperatureStatusBits& b, std::uint16_t raw) {
  auto bit = [raw](int i) { return i >= 0 && i < 16 && ((raw >> i) & 1u) != 0; };
  TemperatureStatus s;
  s.raw = raw;
  s.heater_burnout = bit(b.heater_burnout);
  s.ssr_short = bit(b.ssr_short);
  s.input_error = bit(b.input_error);
  s.ad_error = bit(b.ad_error);
  s.heater_overcurrent = bit(b.heater_overcurrent);
  s.output_on = bit(b.output_on);
  s.alarm1 = bit(b.alarm1);
  s.alarm2 = bit(b.alarm2);
  s.alarm3 = bit(b.alarm3);
  s.manual_mode = bit(b.manual_mode);
  s.autotuning = bit(b.autotuning);
  return s;
}

}  // namespace tf::hal
