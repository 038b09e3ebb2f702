// thermoform-hal: commissioning tool for the machine's I/O. Lists serial ports (to find the
// RS-485 adapter's USB identity), prints the built-in device profiles, checks a machine
// config file, and probes every configured input and field device once.
#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>

#include "tf/hal/machine_config.hpp"
#include "tf/hal/probe.hpp"
#include "tf/hal/profile_docs.hpp"
#include "tf/hal/serial_ports.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "thermoform-hal: the machine's I/O layer. Lists serial ports, prints the field-device profiles, checks a "
      "machine config's io section and probes the configured inputs and devices (outputs are never touched)."};
  bool list_ports = false, print_profiles = false, print_markdown = false;
  std::string check_file, probe_file;
  app.add_flag("--list-serial-ports", list_ports, "print the serial ports with their USB identity as JSON");
  app.add_flag("--print-profiles", print_profiles, "print the built-in device profiles (register tables) as JSON");
  app.add_flag("--print-profiles-markdown", print_markdown, "print the profile tables as markdown (docs/hardware.md)");
  app.add_option("--check-config", check_file, "parse the io section of this machine config file and summarise it");
  app.add_option("--probe", probe_file, "read every input and field device of this machine config once, as JSON (exit 2 if any failed)");
  CLI11_PARSE(app, argc, argv);

  if (list_ports) {
    auto ports = tf::hal::list_serial_ports();
    if (!ports) {
      std::cerr << "thermoform-hal: " << ports.error().message << "\n";
      return 1;
    }
    std::cout << tf::hal::serial_ports_to_json(*ports).dump(2) << "\n";
  }
  if (print_profiles) std::cout << tf::hal::profiles_json().dump(2) << "\n";
  if (print_markdown) std::cout << tf::hal::profiles_markdown();
  if (!check_file.empty()) {
    auto io = tf::hal::load_io_config(check_file);
    if (!io) {
      std::cerr << "thermoform-hal: " << io.error().message << "\n";
      return 1;
    }
    nlohmann::json s = {{"file", check_file},
                        {"buses", io->buses.size()},
                        {"inputs", io->inputs.size()},
                        {"outputs", io->outputs.size()},
                        {"heater_zones", io->heater_zones.size()},
                        {"platform_drive", io->platform_drive.has_value()},
                        {"vacuum_sensor", io->vacuum_sensor.has_value()},
                        {"sheet_temperature_sensor", io->sheet_temperature_sensor.has_value()}};
    std::cout << s.dump(2) << "\n";
  }
  if (!probe_file.empty()) {
    auto io = tf::hal::load_io_config(probe_file);
    if (!io) {
      std::cerr << "thermoform-hal: " << io.error().message << "\n";
      return 1;
    }
    const auto report = tf::hal::probe_io(*io);
    std::cout << report.dump(2) << "\n";
    // Exit 2 when any input or device did not answer, so scripts see it.
    std::function<bool(const nlohmann::json&)> has_error = [&](const nlohmann::json& j) {
      if (j.is_object()) {
        if (j.contains("error")) return true;
        for (const auto& [k, v] : j.items())
          if (has_error(v)) return true;
      } else if (j.is_array()) {
        for (const auto& v : j)
          if (has_error(v)) return true;
      }
      return false;
    };
    if (has_error(report)) return 2;
  }
  if (!list_ports && !print_profiles && !print_markdown && check_file.empty() && probe_file.empty()) {
    std::cout << app.help();
  }
  return 0;
}
