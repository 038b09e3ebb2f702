#pragma once
// thermoform-sim: the controller (tf::fw) against the simulated machine (tf::hil) in one
// process. Shared by main.cpp (flags) and sim_modes.cpp (the two modes).
#include <csignal>
#include <string>

#include <nlohmann/json.hpp>

#include "tf/fw/modbus_server.hpp"
#include "tf/fw/recipe.hpp"

namespace tf::sim_app {

struct Options {
  std::string config_file;  // optional: its "firmware" section overrides the machine's
  std::string modbus_tcp;   // HOST:PORT
  std::string modbus_rtu;   // device
  fw::ModbusServerOptions server;
  double speed = 1.0;       // simulated seconds per wall second
  bool no_sheet = false;
  bool demo_cycle = false;
  std::string recipe_file;
  double duration_s = 0.0;  // 0: until SIGINT/SIGTERM
};

extern volatile std::sig_atomic_t g_stop;

// The default recipe for the simulated machine's sheet (2 mm ABS).
fw::Recipe sim_default_recipe();

int run_realtime(const Options& o, const nlohmann::json& file_config);
int run_demo_cycle(const Options& o, const nlohmann::json& file_config);

}  // namespace tf::sim_app
