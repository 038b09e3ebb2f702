#pragma once
// A recipe as JSON: the keys are the register map's recipe register names without the
// "recipe_" prefix ("sheet_target_c", "raise_speed_mm_s", "zone_1_percent", ...), so the
// file, the registers and their ranges come from one table.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "tf/fw/recipe.hpp"

namespace tf::fw {

// Applies the fields of `j` on top of `base`. Throws FwError naming `where` and the field.
Recipe recipe_from_json(const nlohmann::json& j, const Recipe& base, const std::string& where);
nlohmann::json recipe_to_json(const Recipe& r, int zone_count);

}  // namespace tf::fw
