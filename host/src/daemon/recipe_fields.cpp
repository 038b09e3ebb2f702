#include "daemon/recipe_fields.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "tf/hal/controller_register_map.hpp"

namespace tf::host::daemon {

namespace {

constexpr std::string_view kPrefix = "recipe_";

std::vector<const hal::ControllerRegister*> recipe_registers() {
  std::vector<const hal::ControllerRegister*> out;
  for (const auto& r : hal::controller_register_map())
    if (r.table == hal::RegisterTable::kHoldingRegister && r.name.starts_with(kPrefix)) out.push_back(&r);
  return out;
}

std::string field_name(const hal::ControllerRegister& r) { return r.name.substr(kPrefix.size()); }

// Host-side fields and the JSON type each must have.
struct HostField {
  const char* name;
  nlohmann::json::value_t type;
};
constexpr HostField kHostFields[] = {
    {"name", nlohmann::json::value_t::string},
    {"notes", nlohmann::json::value_t::string},
    {"alignment_tolerance_mm", nlohmann::json::value_t::number_float},
    {"sheet_thickness_mm", nlohmann::json::value_t::number_float},
    {"sheet_width_mm", nlohmann::json::value_t::number_float},
    {"sheet_height_mm", nlohmann::json::value_t::number_float},
};

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string known_fields() {
  std::string s;
  for (const auto& h : kHostFields) s += std::string(s.empty() ? "" : ", ") + h.name;
  for (const auto* r : recipe_registers()) s += ", " + field_name(*r);
  return s;
}

}  // namespace

nlohmann::json validate_recipe(const nlohmann::json& in, const nlohmann::json& defaults) {
  if (!in.is_object()) throw RecipeError("a recipe must be a JSON object of fields, e.g. {\"name\": \"ABS 2 mm\", \"sheet_target_c\": 150}");
  const auto regs = recipe_registers();
  for (const auto& [key, value] : in.items()) {
    bool known = false;
    for (const auto& h : kHostFields) {
      if (key != h.name) continue;
      known = true;
      const bool number_wanted = h.type == nlohmann::json::value_t::number_float;
      if (number_wanted ? !value.is_number() : !value.is_string())
        throw RecipeError("recipe field \"" + key + "\" must be " + (number_wanted ? "a number" : "a string"));
    }
    for (const auto* r : regs) known = known || key == field_name(*r);
    if (!known) throw RecipeError("unknown recipe field \"" + key + "\": remove it (known fields: " + known_fields() + ")");
  }
  nlohmann::json out = nlohmann::json::object();
  for (const auto& h : kHostFields)
    if (in.contains(h.name)) out[h.name] = in[h.name];
    else if (defaults.contains(h.name)) out[h.name] = defaults[h.name];
  if (!out.contains("name") || out["name"].get<std::string>().empty())
    throw RecipeError("recipe field \"name\" is missing: give the recipe a name");
  if (out["name"].get<std::string>().size() > 100) throw RecipeError("recipe field \"name\" is longer than 100 characters: shorten it");
  if (!out.contains("alignment_tolerance_mm")) out["alignment_tolerance_mm"] = kDefaultAlignmentToleranceMm;
  const double tol = out["alignment_tolerance_mm"].get<double>();
  if (!(tol > 0 && tol <= 20)) throw RecipeError("recipe field \"alignment_tolerance_mm\" " + fmt(tol) + " is outside (0, 20] mm");
  for (const auto* r : regs) {
    const std::string f = field_name(*r);
    const nlohmann::json* v = in.contains(f) ? &in[f] : (defaults.contains(f) ? &defaults[f] : nullptr);
    if (!v) throw RecipeError("recipe field \"" + f + "\" is missing: " + r->meaning);
    if (v->is_boolean()) {
      out[f] = v->get<bool>() ? 1 : 0;
      continue;
    }
    if (!v->is_number()) throw RecipeError("recipe field \"" + f + "\" must be a number (" + r->unit + "): " + r->meaning);
    const double x = v->get<double>();
    if (!std::isfinite(x) || x < r->min - 1e-9 || x > r->max + 1e-9)
      throw RecipeError("recipe field \"" + f + "\" = " + fmt(x) + " is outside the controller's range " + fmt(r->min) +
                        " .. " + fmt(r->max) + (r->unit.empty() ? "" : " " + r->unit) + ": " + r->meaning);
    if (r->scale == 1.0 && std::floor(x) != x)
      throw RecipeError("recipe field \"" + f + "\" = " + fmt(x) + " must be a whole number: " + r->meaning);
    out[f] = *v;
  }
  return out;
}

nlohmann::json default_recipe() {
  nlohmann::json j = {{"name", "ABS 2 mm (simulated machine)"},
                      {"notes", "Four zones at full power; heat to 150 C on the IR sensor."},
                      {"alignment_tolerance_mm", kDefaultAlignmentToleranceMm},
                      {"sheet_thickness_mm", 2.0},
                      {"material", 2},
                      {"heater_mode", 0},
                      {"heat_end", 0},
                      {"sheet_target_c", 150.0},
                      {"heat_time_s", 60.0},
                      {"heat_timeout_s", 900},
                      {"soak_s", 1.0},
                      {"raise_speed_mm_s", 100.0},
                      {"lower_speed_mm_s", 100.0},
                      {"vacuum_target_kpa", -60.0},
                      {"vacuum_timeout_s", 15.0},
                      {"vacuum_hold_s", 1.0},
                      {"use_tank", 1},
                      {"cool_s", 2.0},
                      {"blowoff_s", 0.5}};
  for (int z = 1; z <= hal::kControllerMaxZones; ++z)
    j["zone_" + std::to_string(z) + "_percent"] = z <= 4 ? 100.0 : 0.0;
  // Every other controller field (later register-map versions add stages, pre-stretch, plug
  // assist, ...) starts at its "off" value: 0 moved into the register's range.
  for (const auto* r : recipe_registers())
    if (!j.contains(field_name(*r))) j[field_name(*r)] = std::clamp(0.0, r->min, r->max);
  return j;
}

std::uint16_t first_recipe_register() { return recipe_registers().front()->address; }

std::vector<std::uint16_t> encode_recipe_registers(const nlohmann::json& recipe) {
  const auto regs = recipe_registers();
  std::vector<std::uint16_t> words;
  std::uint16_t expect = regs.front()->address;
  for (const auto* r : regs) {
    if (r->address != expect) throw RecipeError("register table: recipe registers are not contiguous at " + r->name);
    ++expect;
    auto raw = hal::encode(hal::as_register_spec(*r), recipe.at(field_name(*r)).get<double>());
    if (!raw) throw RecipeError("recipe field \"" + field_name(*r) + "\": " + raw.error().message);
    words.push_back(*raw);
  }
  return words;
}

nlohmann::json recipe_field_schema() {
  nlohmann::json out = nlohmann::json::array();
  for (const auto* r : recipe_registers())
    out.push_back({{"name", field_name(*r)}, {"unit", r->unit}, {"min", r->min}, {"max", r->max},
                   {"step", r->scale}, {"meaning", r->meaning}, {"register", r->name}, {"address", r->address}});
  return out;
}

}  // namespace tf::host::daemon
