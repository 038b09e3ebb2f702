#pragma once
// Commissioning check: read every configured input and field device once and report each
// value or error (`thermoform-hal --probe CONFIG`). Outputs are never requested or written:
// probing a machine must not switch anything on.
#include <nlohmann/json_fwd.hpp>

#include "tf/hal/machine_config.hpp"

namespace tf::hal {

// {"buses": {name: {"description":.., "ok":..}}, "inputs": {signal: {"value": bool} | {"error":.., "code":..}},
//  "heater_zones": [{"name":.., "temperature_controller": {...}}], "platform_drive": {...},
//  "vacuum_sensor": {"gauge_pressure_kpa":..}, "sheet_temperature_sensor": {"temperature_c":..}}
nlohmann::json probe_io(const IoConfig& io);

}  // namespace tf::hal
