// Recipe JSON through the register table (see recipe_json.hpp).
#include "tf/fw/recipe_json.hpp"

#include <nlohmann/json.hpp>

#include "tf/fw/register_codec.hpp"
#include "tf/hal/controller_register_map.hpp"

namespace tf::fw {

Recipe recipe_from_json(const nlohmann::json& j, const Recipe& base, const std::string& where) {
  if (!j.is_object()) throw FwError(where + ": a recipe must be a JSON object");
  Recipe r = base;
  for (const auto& [key, value] : j.items()) {
    const auto* reg = hal::find_controller_register("recipe_" + key);
    if (!reg || reg->table != hal::RegisterTable::kHoldingRegister)
      throw FwError(where + ": " + key + ": unknown recipe field (docs/register-map.md lists them without the recipe_ prefix)");
    if (!value.is_number() && !value.is_boolean())
      throw FwError(where + ": " + key + ": must be a number");
    const double v = value.is_boolean() ? (value.get<bool>() ? 1.0 : 0.0) : value.get<double>();
    const std::uint16_t raw = to_raw(*reg, v);
    if (!(v >= reg->min && v <= reg->max) || !holding_write_allowed(*reg, raw))
      throw FwError(where + ": " + key + ": " + std::to_string(v) + " " + reg->unit + " outside [" + std::to_string(reg->min) +
                    ", " + std::to_string(reg->max) + "]");
    apply_recipe_write(*reg, raw, r);
  }
  return r;
}

nlohmann::json recipe_to_json(const Recipe& r, int zone_count) {
  nlohmann::json j = nlohmann::json::object();
  std::vector<std::uint16_t> regs(hal::controller_table_size(hal::RegisterTable::kHoldingRegister));
  encode_holding_registers(r, 0, regs);
  for (const auto& reg : hal::controller_register_map()) {
    if (reg.table != hal::RegisterTable::kHoldingRegister || reg.name.rfind("recipe_", 0) != 0) continue;
    if (reg.value == hal::ControllerValue::kRecipeZonePercent && reg.zone >= zone_count) continue;
    j[reg.name.substr(7)] = from_raw(reg, regs[reg.address]);
  }
  return j;
}

}  // namespace tf::fw
