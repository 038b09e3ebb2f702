// prepare on hard models (issue 10): a textured relief height field (an open surface with one
// rim) gives closed, positive-volume molds and an honest formed sheet; a mold whose boolean
// result is corrupted is not written while the other files are; a mold too deep for one sheet
// gets the formability warning and exit 3 with all files; one taller than the chamber gets
// its molds and report and exit 3.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "tf/host/prepare.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/mold_boolean.hpp"
#include "tf/sim/mold/mold_shapes.hpp"

using namespace tf;
namespace fs = std::filesystem;

namespace {

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

// A relief with a 4 x 4 checker texture over it, as OBJ + MTL + PNG.
std::string write_textured_relief(const fs::path& dir, double size_mm, double height_mm, int cells) {
  sim::Image t;
  t.width = t.height = 4;
  for (int i = 0; i < 16; ++i) {
    const bool dark = (i / 4 + i % 4) % 2;
    t.rgb.insert(t.rgb.end(), {static_cast<std::uint8_t>(dark ? 30 : 230), 120, static_cast<std::uint8_t>(dark ? 200 : 40)});
  }
  sim::write_png(t, (dir / "skin.png").string());
  const sim::Mesh relief = sim::make_relief_surface(size_mm * 1e-3, height_mm * 1e-3, cells);
  sim::ObjWriteOptions wo;
  wo.texture_path = "skin.png";
  const std::string path = (dir / "relief.obj").string();
  sim::write_obj(relief, path, wo);
  return path;
}

host::PrepareOptions quick(const std::string& model, const fs::path& out) {
  host::PrepareOptions o;
  o.model_path = model;
  o.out_dir = out.string();
  o.triangles = 1500;
  o.print.dpi = 50;
  o.preview_width_px = 240;
  o.preview_height_px = 180;
  return o;
}

// A mold file read back as a user's slicer would: welded, closed, its volume.
void expect_closed_solid_file(const fs::path& p) {
  ASSERT_TRUE(fs::exists(p)) << p;
  sim::LoadOptions lo;
  lo.load_textures = false;
  const sim::Mesh m = sim::load_model(p.string(), lo);
  EXPECT_TRUE(sim::is_closed_solid(m)) << p;
  EXPECT_GT(sim::enclosed_volume(m), 0) << p;
}

}  // namespace

TEST(PrepareFormability, ReliefGivesClosedMoldsAndAnHonestFormedSheet) {
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = write_textured_relief(d, 150, 15, 30);
  host::PrepareOptions o = quick(model, d / "out");
  o.triangles = 1000;
  const host::PrepareResult r = host::run_prepare(o);
  EXPECT_EQ(r.surface_kind, "rim");
  EXPECT_TRUE(r.mold_error.empty()) << r.mold_error;
  expect_closed_solid_file(d / "out" / "mold-negative.stl");
  expect_closed_solid_file(d / "out" / "mold-positive.stl");
  const nlohmann::json rep = read_json(d / "out" / "report.json");
  ASSERT_TRUE(rep.contains("formability"));
  EXPECT_EQ(rep["surface"]["kind"], "rim");
  const nlohmann::json& f = rep["formability"];
  EXPECT_TRUE(f["simulated"].get<bool>());
  // Every formed-sheet finding has a position; the thickest face outside the webs and folds it
  // reports is a stretched sheet's (issue 10: faces up to 182 mm thick next to 0.002 mm).
  for (const auto& x : f["findings"]) {
    if (x["kind"] == "web" || x["kind"] == "fold" || x["kind"] == "thin_wall") {
      EXPECT_TRUE(x.contains("at_mm")) << x;
    }
  }
  // Nothing on a relief pushes the sheet together: it is drawn onto it and stretched (areal draw
  // ratio 1.04, mean wall 0.97 h0), so no face may be much thicker than the sheet was. At 1000
  // triangles two faces were 1.228 h0 (1.42 / 1.28 / 1.14 / 1.15 / 1.33 h0 at 500 / 700 / 1500 /
  // 2000 / 3000, in places that moved with the mesh, and the mean over a 12 mm disc around each
  // 0.92-1.03 h0): gluing had projected vertices that went 3-4 mm through the relief in one step
  // sideways onto its surface. With the gluing-squeeze refusal (SimulationOptions::
  // max_glue_squeeze) 1.013 / 1.018 / 1.039 / 1.011 / 1.007 h0 at 700 / 1000 / 1500 / 2000 /
  // 3000 (Dec 21).
  const double t0 = sim::Params{}.sheet_thickness_mm;
  EXPECT_LE(f["thickest_outside_webs_and_folds_mm"].get<double>(), 1.1 * t0) << f.dump(1);
  EXPECT_GT(f["thinnest_wall_mm"].get<double>(), 0.0);
  for (const char* file : {"print.png", "preview.png", "thickness.png", "formed.obj"})
    EXPECT_TRUE(fs::exists(d / "out" / file)) << file;
  fs::remove_all(d);
}

TEST(PrepareFormability, AMoldThatFailsItsCheckIsNotWrittenAndTheRestIs) {
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = (d / "pyramid.stl").string();
  sim::write_stl(sim::make_pyramid_mold(0.06, 0.02), model);
  host::PrepareOptions o = quick(model, d / "out");
  o.triangles = 400;
  o.mold.tamper_before_check = [](sim::Mesh& m) { m.F.conservativeResize(m.F.rows() - 2, 3); };
  const host::PrepareResult r = host::run_prepare(o);
  EXPECT_FALSE(fs::exists(d / "out" / "mold-negative.stl"));
  EXPECT_FALSE(fs::exists(d / "out" / "mold-positive.stl"));
  EXPECT_NE(r.mold_error.find("negative mold failed its check"), std::string::npos) << r.mold_error;
  EXPECT_NE(r.mold_error.find("positive mold failed its check"), std::string::npos) << r.mold_error;
  for (const char* file : {"print.png", "preview.png", "thickness.png", "formed.obj", "report.json"})
    EXPECT_TRUE(fs::exists(d / "out" / file)) << file;
  const nlohmann::json rep = read_json(d / "out" / "report.json");
  EXPECT_NE(rep["mold"]["negative"]["error"].get<std::string>().find("open"), std::string::npos);
  fs::remove_all(d);
}

TEST(PrepareFormability, TooDeepAMoldGetsTheWarningAndExit3WithAllFiles) {
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = (d / "tower.stl").string();
  sim::write_stl(sim::make_box({-0.015, -0.015, 0}, {0.015, 0.015, 0.045}), model);  // 30 x 30 x 45 mm: 1.5:1
  const host::test::CliRun run =
      host::test::thermoform("prepare " + model + " --out " + (d / "out").string() + " --triangles 400 --dpi 40");
  EXPECT_EQ(run.exit_code, 3) << run.output;
  EXPECT_NE(run.output.find("cannot form as modelled"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("depth ratio 1.50:1"), std::string::npos) << run.output;
  for (const char* file : {"mold-negative.stl", "mold-positive.stl", "print.png", "print.pdf", "preview.png",
                           "thickness.png", "formed.obj", "registration.json", "report.json"})
    EXPECT_TRUE(fs::exists(d / "out" / file)) << file;
  const nlohmann::json rep = read_json(d / "out" / "report.json");
  EXPECT_FALSE(rep["formability"]["formable"].get<bool>());
  EXPECT_NEAR(rep["formability"]["depth_ratio"].get<double>(), 1.5, 1e-6);
  fs::remove_all(d);
}

TEST(PrepareFormability, TallerThanTheChamberGetsMoldsAndReportAndExit3) {
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = (d / "tall.stl").string();
  sim::write_stl(sim::make_box({-0.09, -0.09, 0}, {0.09, 0.09, 0.16}), model);  // 160 mm > 150 mm chamber
  const host::test::CliRun run = host::test::thermoform("prepare " + model + " --out " + (d / "out").string());
  EXPECT_EQ(run.exit_code, 3) << run.output;
  EXPECT_NE(run.output.find("160.0 mm tall but the chamber is 150.0 mm deep"), std::string::npos) << run.output;
  EXPECT_TRUE(fs::exists(d / "out" / "mold-negative.stl"));
  EXPECT_TRUE(fs::exists(d / "out" / "report.json"));
  EXPECT_FALSE(fs::exists(d / "out" / "print.png"));
  fs::remove_all(d);
}

TEST(PrepareFormability, AnOpenSurfaceThatCannotBeClosedIsRefusedWithTheReason) {
  // An open tube (a cylinder r 20 mm, 30 mm high, without its caps: two rims). No mold can be
  // made of it and a sheet drawn over it lands on nothing the print can map; prepare refuses it
  // at once with the reason and what to do (it used to simulate it, then fail in the print
  // with "the formed sheet lies on none of the model's surface", only formed.obj written).
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = (d / "tube.obj").string();
  {
    std::ofstream f(model);
    const int n = 48;
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < n; ++i)
        f << "v " << 20 * std::cos(2 * M_PI * i / n) << " " << 20 * std::sin(2 * M_PI * i / n) << " " << 30 * k << "\n";
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      f << "f " << i + 1 << " " << j + 1 << " " << n + j + 1 << "\nf " << i + 1 << " " << n + j + 1 << " " << n + i + 1 << "\n";
    }
  }
  const host::test::CliRun run =
      host::test::thermoform("prepare " + model + " --out " + (d / "out").string() + " --triangles 400 --dpi 40");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("tube.obj: the surface is open and cannot be closed: 2 boundary loops"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("close all but one of them in a modeller"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(d / "out" / "formed.obj"));
  fs::remove_all(d);
}

TEST(PrepareFormability, AModelLargerThanTheSheetGetsAFitThatPassesEveryCheck) {
  // A 250 x 250 x 5 mm plate on the default 240 x 260 mm sheet. The refusal names a --fit-mm;
  // run with it, the placement passes (the clamp's own suggestion, 220, was refused next by the
  // registration tags' band, 187 x 207 mm).
  const fs::path d = host::test::temp_dir("tf_prepare_formability");
  const std::string model = (d / "plate.stl").string();
  sim::write_stl(sim::make_box({-0.125, -0.125, 0}, {0.125, 0.125, 0.005}), model);
  const std::string args = "prepare " + model + " --out " + (d / "out").string() + " --triangles 100 --dpi 20";
  const host::test::CliRun big = host::test::thermoform(args);
  EXPECT_EQ(big.exit_code, 1) << big.output;
  const std::string key = "--fit-mm ";
  const size_t at = big.output.find(key);
  ASSERT_NE(at, std::string::npos) << big.output;
  const int fit = std::stoi(big.output.substr(at + key.size()));
  EXPECT_EQ(fit, 187) << big.output;
  const host::test::CliRun fitted = host::test::thermoform(args + " --fit-mm " + std::to_string(fit));
  EXPECT_EQ(fitted.output.find("forming area"), std::string::npos) << fitted.output;
  EXPECT_TRUE(fs::exists(d / "out" / "report.json")) << fitted.output;
  fs::remove_all(d);
}
