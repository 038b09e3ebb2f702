// `thermoform simulate` as a user runs it: a small pyramid given far from the origin in its
// file, a small machine; the formed sheet must overlay the mold file, carry the flat sheet as
// UVs, and the report and the thickness map must be written. Bad input gives one error line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using tf::host::test::CliRun;
using tf::host::test::thermoform;
using tf::host::test::write;

namespace {

// A 60 x 60 x 30 mm pyramid whose base centre is at (500, -300, 20) mm in its file.
std::string pyramid_obj() {
  return "v 470 -330 20\nv 530 -330 20\nv 530 -270 20\nv 470 -270 20\nv 500 -300 50\n"
         "f 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\nf 1 3 2\nf 1 4 3\n";
}

// The paper's parameters on a 120 x 130 mm sheet over a 60 mm deep chamber.
std::string small_machine(const fs::path& dir, double youngs_modulus_pa = 2.75e6) {
  const CliRun defaults = thermoform("params");
  EXPECT_EQ(defaults.exit_code, 0) << defaults.output;
  nlohmann::json p = nlohmann::json::parse(defaults.output);
  p["sheet_width_mm"] = 120;
  p["sheet_length_mm"] = 130;
  p["chamber_depth_mm"] = 60;
  p["relaxation_time_s"] = 0.2;
  p["youngs_modulus_pa"] = youngs_modulus_pa;
  return write(dir / "params.json", p.dump(2));
}

struct Obj {
  std::vector<std::array<double, 3>> v;
  std::vector<std::array<double, 2>> vt;
  int faces = 0;
};

Obj read_obj(const fs::path& p) {
  Obj o;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      std::array<double, 3> a;
      s >> a[0] >> a[1] >> a[2];
      o.v.push_back(a);
    } else if (tag == "vt") {
      std::array<double, 2> a;
      s >> a[0] >> a[1];
      o.vt.push_back(a);
    } else if (tag == "f") {
      ++o.faces;
    }
  }
  return o;
}

}  // namespace

TEST(CmdSimulate, FormedSheetOverlaysTheMoldFileAndCarriesTheFlatSheet) {
  const auto dir = tf::host::test::temp_dir("tf_simulate");
  const std::string mold = write(dir / "pyramid.obj", pyramid_obj());
  const CliRun r = thermoform("simulate --mold " + mold + " --params " + small_machine(dir) +
                              " --triangles 300 --out " + (dir / "formed.obj").string() + " --report " +
                              (dir / "report.json").string() + " --thickness-png " + (dir / "t.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all free vertices glued"), std::string::npos) << r.output;

  const Obj o = read_obj(dir / "formed.obj");
  ASSERT_GT(o.faces, 200);
  ASSERT_EQ(o.v.size(), o.vt.size());
  // UVs: the flat sheet in mm, origin at its centre, inside the 120 x 130 mm sheet's free area.
  size_t centre = 0;
  for (size_t i = 0; i < o.vt.size(); ++i) {
    EXPECT_LE(std::abs(o.vt[i][0]), 60 + 1e-9);
    EXPECT_LE(std::abs(o.vt[i][1]), 65 + 1e-9);
    if (std::hypot(o.vt[i][0], o.vt[i][1]) < std::hypot(o.vt[centre][0], o.vt[centre][1])) centre = i;
  }
  // The sheet's centre lands on the apex (500, -300, 50) mm of the mold in its own file,
  // half a sheet thickness above it; nothing is below the mold's base plane or outside the box.
  EXPECT_NEAR(o.v[centre][0], 500, 3);
  EXPECT_NEAR(o.v[centre][1], -300, 3);
  EXPECT_NEAR(o.v[centre][2], 50.5, 1.5);
  for (const auto& v : o.v) {
    EXPECT_GE(v[2], 20 - 1e-6);
    EXPECT_LE(std::abs(v[0] - 500), 60 + 1e-6);
    EXPECT_LE(std::abs(v[1] + 300), 65 + 1e-6);
  }

  const auto j = nlohmann::json::parse(std::ifstream(dir / "report.json"));
  ASSERT_EQ(j["phases"].size(), 3u);
  EXPECT_EQ(j["phases"][0]["name"], "relaxation");
  EXPECT_EQ(j["phases"][1]["name"], "raise");
  EXPECT_EQ(j["phases"][2]["name"], "vacuum");
  EXPECT_TRUE(j["completed"].get<bool>());
  EXPECT_EQ(j["termination"], "all free vertices glued");
  EXPECT_DOUBLE_EQ(j["contact_fraction"].get<double>(), 1.0);
  EXPECT_LT(j["thickness_min_mm"].get<double>(), j["thickness_mean_mm"].get<double>());
  EXPECT_LT(j["thickness_mean_mm"].get<double>(), j["thickness_max_mm"].get<double>());
  EXPECT_LT(j["thickness_mean_mm"].get<double>(), 1.0);  // stretched over the mold: thinner on average
  EXPECT_NEAR(j["phases"][0]["simulated_time_s"].get<double>(), 0.2, 1e-9);
  EXPECT_GT(j["phases"][2]["newton_iterations"].get<int>(), 0);

  std::ifstream png(dir / "t.png", std::ios::binary);
  char sig[8] = {};
  png.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
}

TEST(CmdSimulate, BadInputGivesOneErrorNamingWhatToChange) {
  const auto dir = tf::host::test::temp_dir("tf_simulate");
  const std::string mold = write(dir / "pyramid.obj", pyramid_obj());
  const CliRun bad_param = thermoform("simulate --mold " + mold + " --params " + small_machine(dir, -5) +
                                      " --triangles 300 --out " + (dir / "f.obj").string());
  EXPECT_NE(bad_param.exit_code, 0) << bad_param.output;
  EXPECT_NE(bad_param.output.find("youngs_modulus_pa"), std::string::npos) << bad_param.output;
  EXPECT_FALSE(fs::exists(dir / "f.obj"));
  const std::string missing = (dir / "none.stl").string();
  const CliRun no_mold = thermoform("simulate --mold " + missing + " --out " + (dir / "f.obj").string());
  EXPECT_NE(no_mold.exit_code, 0);
  EXPECT_NE(no_mold.output.find(missing), std::string::npos) << no_mold.output;
  const CliRun help = thermoform("simulate --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--thickness-png"), std::string::npos);
}
