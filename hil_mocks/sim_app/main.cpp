// thermoform-sim: the one-command simulated machine. The controller (the same tf::fw core,
// runtime, field-device drivers and Modbus server as thermoform-fw) runs against
// tf::hil::SimulatedMachine in this process; the host talks to it as to a real controller.
// thermoform-fw, the program for the machine's board, links none of this.
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "sim_app.hpp"
#include "tf/version.hpp"

namespace tf::sim_app {
volatile std::sig_atomic_t g_stop = 0;
}

namespace {
void on_signal(int) { tf::sim_app::g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace tf::sim_app;
  CLI::App cli{"thermoform-sim: the thermoformer controller against the simulated machine, in one process.\n"
               "Field devices (temperature controllers, drive, transducer, IR sensor) are reached over loopback\n"
               "Modbus through the same drivers as on the machine; serve the host with --modbus-tcp, or run one\n"
               "cycle with --demo-cycle (docs/hil.md)."};
  Options o;
  cli.add_option("--config", o.config_file, "JSON file whose \"firmware\" section overrides the simulated machine's");
  cli.add_option("--modbus-tcp", o.modbus_tcp, "Serve the host over Modbus TCP on HOST:PORT (port 0: any free port)");
  cli.add_option("--modbus-rtu", o.modbus_rtu, "Serve the host over Modbus RTU on this serial device");
  cli.add_option("--max-clients", o.server.max_clients, "Modbus TCP connections at once (then the least recently active is closed)")
      ->capture_default_str()->check(CLI::Range(1, 256));
  cli.add_option("--idle-timeout-s", o.server.idle_timeout_s, "Close a Modbus TCP connection silent this long")
      ->capture_default_str()->check(CLI::Range(0.5, 86400.0));
  cli.add_option("--speed", o.speed, "Simulated seconds per wall second")->capture_default_str()->check(CLI::Range(0.1, 50.0));
  cli.add_flag("--no-sheet", o.no_sheet, "Start without a clamped sheet");
  cli.add_flag("--demo-cycle", o.demo_cycle, "Run one complete cycle as fast as possible, print its phases, exit 0 if Done");
  cli.add_option("--recipe", o.recipe_file, "Recipe JSON staged at start (fields: docs/register-map.md without recipe_)");
  cli.add_option("--duration-s", o.duration_s, "Exit after this many seconds (0: run until SIGINT/SIGTERM)");
  cli.set_version_flag("--version", std::string("thermoform-sim ") + tf::kVersion);
  CLI11_PARSE(cli, argc, argv);
  try {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    nlohmann::json file = nlohmann::json::object();
    if (!o.config_file.empty()) {
      std::ifstream f(o.config_file);
      if (!f) throw tf::fw::FwError(o.config_file + ": cannot open the config file (check the path)");
      try {
        file = nlohmann::json::parse(f);
      } catch (const nlohmann::json::exception& e) {
        throw tf::fw::FwError(o.config_file + ": not valid JSON: " + e.what());
      }
    }
    return o.demo_cycle ? run_demo_cycle(o, file) : run_realtime(o, file);
  } catch (const std::exception& e) {
    std::cerr << "thermoform-sim: " << e.what() << "\n";
    return 1;
  }
}
