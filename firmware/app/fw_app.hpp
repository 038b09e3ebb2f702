#pragma once
// Pieces of thermoform-fw shared by its modes (main.cpp: flags; hil_modes.cpp: --hil).
#include <string>

#include <nlohmann/json.hpp>

#include "tf/fw/firmware_config.hpp"
#include "tf/fw/modbus_server.hpp"
#include "tf/fw/recipe.hpp"

namespace tf::fw::app {

struct Options {
  std::string config_file;
  std::string modbus_tcp;  // HOST:PORT
  std::string modbus_rtu;  // device
  ModbusServerOptions server;
  bool hil = false;
  double hil_speed = 1.0;
  bool hil_no_sheet = false;
  bool demo_cycle = false;
  std::string recipe_file;
  double duration_s = 0.0;  // 0: until SIGINT/SIGTERM
};

extern volatile bool g_stop;

// The default recipe for the simulated machine's sheet (2 mm ABS).
Recipe hil_default_recipe();
// The firmware section defaults for the simulated machine, overridden by `overrides`.
nlohmann::json hil_firmware_section(const nlohmann::json& overrides);
// Starts the host server(s) named by the options (none if neither flag is set).
std::unique_ptr<ControllerModbusServer> start_server(const Options& o, HostMailbox& mb, const FirmwareConfig& cfg);

int run_hil(const Options& o, const nlohmann::json& file_config);
int run_demo_cycle(const Options& o, const nlohmann::json& file_config);

}  // namespace tf::fw::app
