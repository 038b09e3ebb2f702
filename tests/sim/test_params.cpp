// Parameters: the defaults are the paper's calibrated values and setup; bad files give one
// error naming the file and the field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "mesh_test_files.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/params.hpp"

using namespace tf::sim;

namespace {

std::string error_of(const std::string& json) {
  try {
    params_from_json_text(json, "p.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Params, DefaultsAreThePapersValues) {
  const Params p;
  EXPECT_EQ(p.youngs_modulus_pa, 2.75e6);
  EXPECT_EQ(p.creep_per_s, 500.0);
  EXPECT_EQ(p.yield_strain, 0.1);
  EXPECT_EQ(p.viscosity_s, 2.5e-5);
  EXPECT_EQ(p.poisson_ratio, 0.35);
  EXPECT_EQ(p.density_kg_per_m3, 1330.0);
  EXPECT_EQ(p.sheet_width_mm, 240.0);
  EXPECT_EQ(p.sheet_length_mm, 260.0);
  EXPECT_EQ(p.sheet_thickness_mm, 1.0);
  EXPECT_EQ(p.vacuum_pressure_kpa, 80.0);
  EXPECT_EQ(p.raise_speed_m_per_s, 0.1);
  EXPECT_NO_THROW(validate(p));
}

TEST(Params, EmptyObjectGivesDefaultsAndTextRoundTrips) {
  const Params d = params_from_json_text("{}");
  EXPECT_EQ(d.youngs_modulus_pa, 2.75e6);
  Params p;
  p.creep_per_s = 123.5;
  p.sheet_width_mm = 300;
  const Params r = params_from_json_text(params_to_json_text(p));
  for (const auto& s : param_table()) EXPECT_EQ(r.*(s.member), p.*(s.member)) << s.name;
}

TEST(Params, EveryFieldNameCarriesItsUnitAndIsInTheSchema) {
  const auto schema = nlohmann::json::parse(params_json_schema());
  EXPECT_FALSE(schema["additionalProperties"].get<bool>());
  int calibrated = 0;
  for (const auto& s : param_table()) {
    ASSERT_TRUE(schema["properties"].contains(std::string(s.name))) << s.name;
    const std::string n(s.name);
    const bool unit_suffix = n.ends_with("_pa") || n.ends_with("_per_s") || n.ends_with("_strain") || n.ends_with("_s") ||
                             n.ends_with("_ratio") || n.ends_with("_kg_per_m3") || n.ends_with("_mm") ||
                             n.ends_with("_kpa") || n.ends_with("_m_per_s") || n.ends_with("_m_per_s2");
    EXPECT_TRUE(unit_suffix) << n;
    EXPECT_EQ(schema["properties"][n]["default"].get<double>(), Params{}.*(s.member)) << n;
    calibrated += s.calibrated;
  }
  EXPECT_EQ(calibrated, 4);  // Young's modulus, creep, yield, viscosity (paper §3.3)
}

TEST(Params, UnknownFieldIsAnErrorNamingIt) {
  const std::string e = error_of(R"({"youngs_modulus": 1e6})");
  EXPECT_NE(e.find("p.json"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown field 'youngs_modulus'"), std::string::npos) << e;
}

TEST(Params, WrongTypeIsAnErrorNamingTheField) {
  const std::string e = error_of(R"({"creep_per_s": "fast"})");
  EXPECT_NE(e.find("creep_per_s must be a number"), std::string::npos) << e;
  EXPECT_NE(error_of(R"({"creep_per_s": [1]})").find("creep_per_s"), std::string::npos);
}

TEST(Params, OutOfRangeIsAnErrorNamingTheField) {
  const std::string e = error_of(R"({"poisson_ratio": 0.6})");
  EXPECT_NE(e.find("poisson_ratio = 0.6"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
  EXPECT_NE(error_of(R"({"sheet_width_mm": -5})").find("sheet_width_mm"), std::string::npos);
}

TEST(Params, NanAndInfinityAreErrors) {
  // JSON has no NaN literal: a file with one is not JSON; set_param sees the value itself.
  EXPECT_NE(error_of(R"({"viscosity_s": NaN})").find("not valid JSON"), std::string::npos);
  Params p;
  try {
    set_param(p, "viscosity_s", std::nan(""));
    ADD_FAILURE() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("viscosity_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(set_param(p, "yield_strain", INFINITY), Error);
  // A number too large for a double: nlohmann-json refuses it (out_of_range), reported as bad JSON.
  const std::string big = error_of(R"({"youngs_modulus_pa": 1e999})");
  EXPECT_NE(big.find("p.json: not valid JSON"), std::string::npos) << big;
  EXPECT_NE(big.find("1e999"), std::string::npos) << big;
}

TEST(Params, NotAnObjectAndBrokenJson) {
  EXPECT_NE(error_of("[1, 2]").find("JSON object"), std::string::npos);
  EXPECT_NE(error_of("{\"creep_per_s\": ").find("not valid JSON"), std::string::npos);
}

TEST(Params, LoadParamsNamesTheMissingFile) {
  try {
    load_params("/nonexistent/PARAMS.json");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/PARAMS.json"), std::string::npos);
  }
  const auto dir = tf::sim::testing::temp_dir();
  const auto path = tf::sim::testing::write_text(dir / "P.json", R"({"vacuum_pressure_kpa": 60, "description": "lab"})");
  EXPECT_EQ(load_params(path).vacuum_pressure_kpa, 60.0);
}

TEST(Params, SetParamUnknownAndValid) {
  Params p;
  EXPECT_THROW(set_param(p, "nope", 1.0), Error);
  set_param(p, "creep_per_s", 250.0);
  EXPECT_EQ(p.creep_per_s, 250.0);
  EXPECT_THROW(set_param(p, "creep_per_s", -1.0), Error);
  EXPECT_EQ(p.creep_per_s, 250.0);  // a rejected value leaves the field as it was
}

TEST(Params, YieldReadingIsAWholeNumberChoiceDefaultingToThePapersText) {
  EXPECT_EQ(Params{}.yield_on_elastic_strain, 0.0);  // total strain, as the paper writes it
  EXPECT_EQ(params_from_json_text(R"({"yield_on_elastic_strain": 1})").yield_on_elastic_strain, 1.0);
  const std::string half = error_of(R"({"yield_on_elastic_strain": 0.5})");
  EXPECT_NE(half.find("p.json: yield_on_elastic_strain = 0.5 must be a whole number"), std::string::npos) << half;
  EXPECT_NE(error_of(R"({"yield_on_elastic_strain": 2})").find("out of range"), std::string::npos);
  Params p;
  EXPECT_THROW(set_param(p, "yield_on_elastic_strain", 0.25), Error);
  const auto schema = nlohmann::json::parse(params_json_schema());
  EXPECT_EQ(schema["properties"]["yield_on_elastic_strain"]["type"], "integer");
  EXPECT_EQ(schema["properties"]["yield_strain"]["type"], "number");
}

TEST(Params, HardeningRatioDefaultsToThePapersLawAndRefusesNegatives) {
  EXPECT_EQ(Params{}.plastic_hardening_ratio, 0.0);  // no hardening, as in the paper
  EXPECT_EQ(params_from_json_text(R"({"plastic_hardening_ratio": 0.5})").plastic_hardening_ratio, 0.5);
  const std::string negative = error_of(R"({"plastic_hardening_ratio": -0.1})");
  EXPECT_NE(negative.find("plastic_hardening_ratio"), std::string::npos) << negative;
  EXPECT_NE(negative.find("out of range"), std::string::npos) << negative;
  const auto schema = nlohmann::json::parse(params_json_schema());
  EXPECT_EQ(schema["properties"]["plastic_hardening_ratio"]["type"], "number");
  EXPECT_EQ(schema["properties"]["plastic_hardening_ratio"]["default"], 0.0);
}
