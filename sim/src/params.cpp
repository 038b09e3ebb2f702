#include "tf/sim/params.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

using G = ParamGroup;
constexpr ParamSpec kParamTable[] = {
    {"youngs_modulus_pa", "Pa", G::kMaterial, &Params::youngs_modulus_pa, 1e3, 1e10, true,
     "Young's modulus Y of the heated sheet (paper's grid: 5e5 to 5e6)"},
    {"creep_per_s", "1/s", G::kMaterial, &Params::creep_per_s, 0.0, 1e5, true,
     "creep rate c_creep of the plastic flow above yield (paper's grid: 0 to 1000)"},
    {"yield_strain", "1", G::kMaterial, &Params::yield_strain, 0.0, 10.0, true,
     "yield strain c_yield, against the Frobenius norm of the Green strain (paper's grid: 0 to 0.1)"},
    {"yield_on_elastic_strain", "1", G::kMaterial, &Params::yield_on_elastic_strain, 0.0, 1.0, false,
     "which strain the yield test reads: 0 = the total strain (the paper's text, default), 1 = the "
     "elastic strain (Mueller and Gross, whom the paper cites); with 1 the creep stops at the yield surface",
     true},
    {"plastic_hardening_ratio", "1", G::kMaterial, &Params::plastic_hardening_ratio, 0.0, 100.0, false,
     "strain-hardening modulus H of the creep as a fraction of Y: the creep relaxes the elastic strain "
     "toward H/Y times the plastic strain, d eps^p/dt = c_creep (eps^e - (H/Y) eps^p); 0 = the paper's "
     "law (no hardening: the thinnest wall then thins without limit as the mesh is refined)"},
    {"viscosity_s", "s", G::kMaterial, &Params::viscosity_s, 0.0, 1.0, true,
     "viscosity o of the dissipative potential (o/dt) E(x_k+1; x_k) (paper's grid: 0 to 1e-4)"},
    {"poisson_ratio", "1", G::kMaterial, &Params::poisson_ratio, 0.0, 0.499, false,
     "Poisson's ratio of the sheet"},
    {"density_kg_per_m3", "kg/m^3", G::kMaterial, &Params::density_kg_per_m3, 1.0, 1e5, false,
     "density of the sheet material"},
    {"sheet_width_mm", "mm", G::kSheet, &Params::sheet_width_mm, 10.0, 5000.0, false,
     "sheet size along x (left to right seen by the operator)"},
    {"sheet_length_mm", "mm", G::kSheet, &Params::sheet_length_mm, 10.0, 5000.0, false,
     "sheet size along y (away from the operator)"},
    {"sheet_thickness_mm", "mm", G::kSheet, &Params::sheet_thickness_mm, 0.05, 20.0, false,
     "sheet thickness before forming"},
    {"clamp_overlap_mm", "mm", G::kSheet, &Params::clamp_overlap_mm, 0.0, 200.0, false,
     "width of the sheet border held by the clamp frame on each side"},
    {"vacuum_pressure_kpa", "kPa", G::kMachine, &Params::vacuum_pressure_kpa, 0.0, 101.325, false,
     "pressure difference the vacuum pulls across the sheet"},
    {"raise_speed_m_per_s", "m/s", G::kMachine, &Params::raise_speed_m_per_s, 1e-4, 10.0, false,
     "speed at which the platform raises the mold"},
    {"chamber_depth_mm", "mm", G::kMachine, &Params::chamber_depth_mm, 1.0, 2000.0, false,
     "height of the clamp plane above the platform top when the platform is lowered"},
    {"mold_final_height_mm", "mm", G::kMachine, &Params::mold_final_height_mm, -2000.0, 2000.0, false,
     "where the mold's base ends after the raise, relative to the clamp plane (+ above)"},
    {"gravity_m_per_s2", "m/s^2", G::kMachine, &Params::gravity_m_per_s2, 0.0, 100.0, false,
     "gravitational acceleration"},
    {"relaxation_time_s", "s", G::kMachine, &Params::relaxation_time_s, 0.0, 100.0, false,
     "duration of the relaxation phase (sheet sags under gravity before the raise)"},
    {"vacuum_max_time_s", "s", G::kMachine, &Params::vacuum_max_time_s, 0.0, 1000.0, false,
     "the vacuum phase ends at this simulated time if free vertices remain"},
};

std::string_view group_name(ParamGroup g) {
  switch (g) {
    case G::kMaterial: return "material";
    case G::kSheet: return "sheet";
    case G::kMachine: return "machine";
  }
  return "?";
}

void check_range(const ParamSpec& s, double v, std::string_view source) {
  std::ostringstream msg;
  if (!std::isfinite(v)) {
    msg << source << ": " << s.name << " is " << v << "; give a finite number in [" << s.min
        << ", " << s.max << "] " << s.unit;
    throw Error(msg.str());
  }
  if (v < s.min || v > s.max) {
    msg << source << ": " << s.name << " = " << v << " " << s.unit << " is out of range; allowed ["
        << s.min << ", " << s.max << "] " << s.unit << " (" << s.description << ")";
    throw Error(msg.str());
  }
  if (s.integer && v != std::floor(v)) {
    msg << source << ": " << s.name << " = " << v << " must be a whole number in [" << s.min << ", " << s.max
        << "] (" << s.description << ")";
    throw Error(msg.str());
  }
}

}  // namespace

std::span<const ParamSpec> param_table() { return kParamTable; }

const ParamSpec* find_param(std::string_view name) {
  for (const auto& s : kParamTable)
    if (s.name == name) return &s;
  return nullptr;
}

void validate(const Params& p, std::string_view source) {
  for (const auto& s : kParamTable) check_range(s, p.*(s.member), source);
}

void set_param(Params& p, std::string_view name, double value) {
  const ParamSpec* s = find_param(name);
  if (!s) throw Error("unknown parameter '" + std::string(name) + "'; see `thermoform params --schema`");
  check_range(*s, value, "parameter");
  p.*(s->member) = value;
}

Params params_from_json_text(std::string_view json_text, std::string_view source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for 1e999
    throw Error(std::string(source) + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw Error(std::string(source) + ": expected a JSON object of parameters");
  Params p;
  for (const auto& [key, value] : j.items()) {
    if (key == "description" && value.is_string()) continue;  // free text for the user
    const ParamSpec* s = find_param(key);
    if (!s)
      throw Error(std::string(source) + ": unknown field '" + key +
                  "'; the fields are listed by `thermoform params --schema`");
    if (!value.is_number())
      throw Error(std::string(source) + ": " + key + " must be a number in " + std::string(s->unit) +
                  ", got " + value.dump());
    double v = value.get<double>();
    check_range(*s, v, source);
    p.*(s->member) = v;
  }
  return p;
}

Params load_params(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the parameter file (does it exist and is it readable?)");
  std::stringstream buf;
  buf << in.rdbuf();
  return params_from_json_text(buf.str(), path);
}

std::string params_to_json_text(const Params& p) {
  nlohmann::ordered_json j;
  for (const auto& s : kParamTable) j[std::string(s.name)] = p.*(s.member);
  return j.dump(2) + "\n";
}

std::string params_json_schema() {
  nlohmann::ordered_json props;
  const Params defaults;
  for (const auto& s : kParamTable) {
    nlohmann::ordered_json f;
    f["type"] = s.integer ? "integer" : "number";
    f["description"] = std::string(s.description) + " [" + std::string(s.unit) + "]";
    f["minimum"] = s.min;
    f["maximum"] = s.max;
    f["default"] = defaults.*(s.member);
    f["x-group"] = std::string(group_name(s.group));
    f["x-unit"] = std::string(s.unit);
    f["x-calibrated"] = s.calibrated;
    props[std::string(s.name)] = f;
  }
  props["description"] = {{"type", "string"}, {"description", "free text"}};
  nlohmann::ordered_json schema;
  schema["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  schema["title"] = "thermoform material and machine parameters";
  schema["type"] = "object";
  schema["additionalProperties"] = false;
  schema["properties"] = props;
  return schema.dump(2) + "\n";
}

}  // namespace tf::sim
