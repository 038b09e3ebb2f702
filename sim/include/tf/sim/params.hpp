#pragma once
// Material and machine parameters: one table (params.cpp, kParamTable) is the single source
// of truth for every field's JSON name, unit, default, range and meaning. The JSON file, the
// JSON Schema (`thermoform params --schema`), the docs and the grid search all come from it.
// Defaults are the paper's calibrated values and setup (Computational Thermoforming §3.3).
#include <span>
#include <string>
#include <string_view>

namespace tf::sim {

struct Params {
  // Material (the four the calibration fits come first).
  double youngs_modulus_pa = 2.75e6;   // Y
  double creep_per_s = 500.0;          // c_creep
  double yield_strain = 0.1;           // c_yield, compared with the Frobenius norm of the strain
  double yield_on_elastic_strain = 0;  // 0: yield tested on the total strain (the paper's text),
                                       // 1: on the elastic strain (Mueller and Gross)
  double plastic_hardening_ratio = 0;  // kappa = H / Y of d eps^p/dt = c (eps^e - kappa eps^p);
                                       // 0 in the paper (no hardening)
  double viscosity_s = 2.5e-5;         // o in E_visc = (o / dt) E(x_{k+1}; x_k)
  double poisson_ratio = 0.35;
  double density_kg_per_m3 = 1330.0;
  // Sheet.
  double sheet_width_mm = 240.0;       // along x
  double sheet_length_mm = 260.0;      // along y
  double sheet_thickness_mm = 1.0;
  double clamp_overlap_mm = 10.0;      // the clamp frame covers this much of each sheet edge
  // Machine and process.
  double vacuum_pressure_kpa = 80.0;
  double raise_speed_m_per_s = 0.1;
  double chamber_depth_mm = 150.0;     // clamp plane height above the lowered platform top
  double mold_final_height_mm = 0.0;   // mold base's final height relative to the clamp plane
  double gravity_m_per_s2 = 9.81;
  double relaxation_time_s = 1.0;
  double vacuum_max_time_s = 5.0;
};

enum class ParamGroup { kMaterial, kSheet, kMachine };

struct ParamSpec {
  std::string_view name;         // JSON field name, unit in the name
  std::string_view unit;         // SI or display unit, for docs and the schema
  ParamGroup group;
  double Params::*member;
  double min;                    // inclusive
  double max;                    // inclusive
  bool calibrated;               // one of the paper's four grid-searched parameters
  std::string_view description;
  bool integer = false;          // only whole numbers (a choice between readings: 0 or 1)
};

std::span<const ParamSpec> param_table();
const ParamSpec* find_param(std::string_view name);

// Parse a PARAMS.json text. Missing fields keep their defaults; unknown fields, non-numbers,
// NaN/Inf and out-of-range values throw tf::sim::Error naming the file and the field.
Params params_from_json_text(std::string_view json_text, std::string_view source = "<params>");
Params load_params(const std::string& path);
std::string params_to_json_text(const Params& p);      // every field, pretty-printed
std::string params_json_schema();                      // JSON Schema (draft 2020-12)

// Check every field's range; throws tf::sim::Error naming the first bad field.
void validate(const Params& p, std::string_view source = "<params>");
// Set one field by name (grid search, CLI overrides); validates the value.
void set_param(Params& p, std::string_view name, double value);

}  // namespace tf::sim
