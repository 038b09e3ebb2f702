#pragma once
// A recipe as the daemon stores it: the controller's recipe registers by name (the holding
// registers named recipe_*, without that prefix, straight from the register table in
// tf/hal/controller_register_map.hpp, so the names, units and ranges have one source) plus
// the host's own fields (name, notes, sheet, alignment tolerance).
//
//   {"name": "ABS 2 mm", "material": 2, "sheet_target_c": 150, "zone_1_percent": 100, ...,
//    "alignment_tolerance_mm": 0.3, "sheet_thickness_mm": 2, "notes": ""}
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tf::host::daemon {

// A recipe that cannot be used: the message names the field and what to change.
struct RecipeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr double kDefaultAlignmentToleranceMm = 0.3;

// Validates `in` (every field known, every value a number inside its register's range, the
// host fields of the right type) and returns the complete recipe: missing controller fields
// take their value from `defaults`. Throws RecipeError naming the first bad field.
nlohmann::json validate_recipe(const nlohmann::json& in, const nlohmann::json& defaults);

// The built-in starting point: 2 mm ABS on four zones at full power, short hold times.
nlohmann::json default_recipe();

// The recipe's controller fields encoded as the holding registers from recipe_material up to
// the last recipe register (for one FC 16 write starting at first_recipe_register()).
std::vector<std::uint16_t> encode_recipe_registers(const nlohmann::json& recipe);
std::uint16_t first_recipe_register();

// Names and meanings of the controller fields (for the console's recipe editor).
nlohmann::json recipe_field_schema();

}  // namespace tf::host::daemon
