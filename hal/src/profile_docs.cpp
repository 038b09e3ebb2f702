#include "tf/hal/profile_docs.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "tf/hal/devices/analog_input.hpp"
#include "tf/hal/devices/platform_drive.hpp"
#include "tf/hal/devices/temperature_controller.hpp"

namespace tf::hal {
namespace {

std::string hex4(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04X", v & 0xFFFFu);
  return b;
}

nlohmann::json bits_json(const TemperatureStatusBits& b) {
  nlohmann::json j = nlohmann::json::object();
  auto put = [&](const char* name, int bit) {
    if (bit >= 0) j[name] = bit;
  };
  put("heater_burnout", b.heater_burnout);
  put("ssr_short", b.ssr_short);
  put("input_error", b.input_error);
  put("ad_error", b.ad_error);
  put("heater_overcurrent", b.heater_overcurrent);
  put("output_on", b.output_on);
  put("alarm1", b.alarm1);
  put("alarm2", b.alarm2);
  put("alarm3", b.alarm3);
  put("manual_mode", b.manual_mode);
  put("autotuning", b.autotuning);
  return j;
}

std::string bits_markdown(const TemperatureStatusBits& b) {
  std::string s;
  auto put = [&](const char* name, int bit) {
    if (bit >= 0) s += (s.empty() ? "" : ", ") + std::string(name) + " = bit " + std::to_string(bit);
  };
  put("heater_burnout", b.heater_burnout);
  put("ssr_short", b.ssr_short);
  put("input_error", b.input_error);
  put("ad_error", b.ad_error);
  put("heater_overcurrent", b.heater_overcurrent);
  put("output_on", b.output_on);
  put("alarm1", b.alarm1);
  put("alarm2", b.alarm2);
  put("alarm3", b.alarm3);
  put("manual_mode", b.manual_mode);
  put("autotuning", b.autotuning);
  return s;
}

}  // namespace

nlohmann::json profiles_json() {
  nlohmann::json tcs = nlohmann::json::array();
  for (const auto* p : temperature_controller_profiles()) {
    tcs.push_back({{"id", p->id},
                   {"name", p->display_name},
                   {"write_protocol", p->protocol == TemperatureWriteProtocol::kOmronOperationCommands
                                          ? "omron_operation_commands"
                                          : "plain"},
                   {"status_bits", bits_json(p->bits)},
                   {"registers", register_rows_json(p->rows())}});
  }
  const auto& d = delta_vfd_el_profile();
  nlohmann::json drive = {{"id", d.id},
                          {"name", d.display_name},
                          {"max_frequency_hz", d.max_frequency_hz},
                          {"command_values",
                           {{"stop", hex4(d.cmd_stop)},
                            {"run_forward", hex4(d.cmd_run_forward)},
                            {"run_reverse", hex4(d.cmd_run_reverse)},
                            {"fault_reset", hex4(d.fault_reset_value)},
                            {"running_mask", hex4(d.running_mask)},
                            {"running_value", hex4(d.running_value)},
                            {"direction_mask", hex4(d.direction_mask)},
                            {"reverse_value", hex4(d.reverse_value)},
                            {"verify", d.command_values_verify},
                            {"source", d.command_values_source}}},
                          {"registers", register_rows_json(d.rows())}};
  const auto vac = example_vacuum_transducer_spec();
  const auto ir = example_ir_sensor_spec();
  nlohmann::json analog = nlohmann::json::array();
  for (const auto* s : {&vac, &ir}) {
    analog.push_back({{"registers", register_rows_json({&s->value})},
                      {"offset", s->offset},
                      {"valid_range", {s->min_valid, s->max_valid}}});
  }
  return {{"temperature_controllers", tcs}, {"platform_drives", {drive}}, {"analog_input_examples", analog}};
}

std::string profiles_markdown() {
  std::string s;
  for (const auto* p : temperature_controller_profiles()) {
    s += "#### " + std::string(p->display_name) + " (`" + std::string(p->id) + "`)\n\n";
    s += register_rows_markdown(p->rows());
    s += "\nStatus bits: " + bits_markdown(p->bits) + ".\n";
    s += p->protocol == TemperatureWriteProtocol::kOmronOperationCommands
             ? "Writes: operation command 0x0001 (communications writing ON), then 0x0401 (RAM write mode), "
               "before the first write and again after a refused write; run/stop: 0x0100 / 0x0101.\n\n"
             : "Writes: plain FC 06; run/stop: coil write (1 = stop).\n\n";
  }
  const auto& d = delta_vfd_el_profile();
  s += "#### " + std::string(d.display_name) + " (`" + std::string(d.id) + "`)\n\n";
  s += register_rows_markdown(d.rows());
  s += "\nCommand word: stop " + hex4(d.cmd_stop) + ", run forward " + hex4(d.cmd_run_forward) + ", run reverse " +
       hex4(d.cmd_run_reverse) + "; fault reset " + hex4(d.fault_reset_value) + " to fault_reset. Status: running when (status & " +
       hex4(d.running_mask) + ") == " + hex4(d.running_value) + ", reverse when (status & " + hex4(d.direction_mask) +
       ") == " + hex4(d.reverse_value) + "; fault code = low byte of fault_code. " +
       (d.command_values_verify ? "**verify**: " : "") + std::string(d.command_values_source) + ".\n\n";
  const auto vac = example_vacuum_transducer_spec();
  const auto ir = example_ir_sensor_spec();
  s += "#### Analog input examples (vacuum transducer, IR sensor)\n\n";
  s += register_rows_markdown({&vac.value, &ir.value});
  return s;
}

}  // namespace tf::hal
