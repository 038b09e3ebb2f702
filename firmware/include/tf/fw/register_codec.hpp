#pragma once
// Between the controller register table (tf/hal/controller_register_map.hpp) and the
// core's structures: status → input registers, recipe ↔ holding registers, write checks.
#include <cstdint>
#include <span>
#include <string>

#include "tf/fw/control_core.hpp"
#include "tf/hal/controller_register_map.hpp"

namespace tf::fw {

// raw register value for an engineering value, saturated to the register's range.
std::uint16_t to_raw(const hal::ControllerRegister& reg, double value);
double from_raw(const hal::ControllerRegister& reg, std::uint16_t raw);

// Fills `regs` (controller_table_size(input) entries) from a status snapshot.
// watchdog_feeds: the runtime's count of hardware-watchdog feeds.
void encode_input_registers(const Outputs& out, const Inputs& in, int zone_count, std::span<std::uint16_t> regs,
                            std::uint32_t watchdog_feeds = 0);
// Fills `regs` (controller_table_size(holding) entries) from the staged recipe.
void encode_holding_registers(const Recipe& recipe, std::uint32_t heartbeat, std::span<std::uint16_t> regs);
// True if `raw` is an allowed value of the holding register (range of the table row).
bool holding_write_allowed(const hal::ControllerRegister& reg, std::uint16_t raw);
// Applies a recipe register write (not command/heartbeat) to `recipe`.
void apply_recipe_write(const hal::ControllerRegister& reg, std::uint16_t raw, Recipe& recipe);

// docs/register-map.md: the table plus the state, fault and recipe-check codes.
std::string register_map_markdown();

}  // namespace tf::fw
