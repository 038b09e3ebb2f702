// prepare's formed.obj overlays the MODEL file, and `thermoform invert` on it with the
// original model and the same --up / --fit-mm gives prepare's own print: a box modelled with y
// up at 5 times its size on the sheet goes through prepare (--up y --fit-mm 60), then through
// invert_formed_file (what `thermoform invert` runs) and `thermoform invert` itself.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "cli_run.hpp"
#include "tf/host/prepare.hpp"
#include "tf/host/prepare_placement.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/print/print_output.hpp"

using namespace tf;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tf_prepare_placement_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A box in the file's units, y up: x in [-150, 150], y in [0, 100], z in [-100, 100]; every
// face carries the whole texture (a 4 x 4 checker).
void write_y_up_box(const fs::path& dir) {
  sim::Image t;
  t.width = t.height = 4;
  for (int i = 0; i < 16; ++i) {
    const bool dark = (i / 4 + i % 4) % 2;
    t.rgb.push_back(dark ? 20 : 240);
    t.rgb.push_back(dark ? 40 : 200);
    t.rgb.push_back(dark ? 160 : 30);
  }
  sim::write_png_with_dpi(t, 72, (dir / "skin.png").string());
  std::ofstream mtl(dir / "box.mtl");
  mtl << "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n";
  std::ofstream f(dir / "box.obj");
  f << "mtllib box.mtl\nusemtl skin\n";
  for (int i = 0; i < 8; ++i)
    f << "v " << ((i & 1) ? 150 : -150) << " " << ((i & 2) ? 100 : 0) << " " << ((i & 4) ? 100 : -100) << "\n";
  f << "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
  // Quads wound counter-clockwise seen from outside (vertex index = 1 + x + 2 y + 4 z bits).
  const int q[6][4] = {{1, 5, 7, 3}, {2, 4, 8, 6}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 3, 4, 2}, {5, 6, 8, 7}};
  for (const auto& s : q) {
    f << "f " << s[0] << "/1 " << s[1] << "/2 " << s[2] << "/3\n";
    f << "f " << s[0] << "/1 " << s[2] << "/3 " << s[3] << "/4\n";
  }
}

}  // namespace

TEST(PreparePlacement, TransformRoundTripsAndMatchesPlaceOnPlatform) {
  sim::Mesh m;
  m.V.resize(3, 3);
  m.V << 1, 2, 3, -4, 5, 0.5, 7, -1, 2;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  const sim::Vertices file = m.V;
  sim::PlacementOptions po;
  po.up = "-x";
  po.fit_m = 0.05;
  const sim::Placement p = sim::place_on_platform(m, po);
  EXPECT_LT((host::to_platform(p, file) - m.V).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((host::to_model_file(p, m.V) - file).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(PreparePlacement, FormedObjOverlaysTheModelFileAndInvertReproducesThePrint) {
  const fs::path d = temp_dir("overlay");
  write_y_up_box(d);
  host::PrepareOptions o;
  o.model_path = (d / "box.obj").string();
  o.out_dir = (d / "out").string();
  o.up = "y";
  o.fit_mm = 60;  // 300 file units -> 60 mm: scale 0.2
  o.triangles = 1500;
  o.print.dpi = 60;
  o.preview_width_px = 160;
  o.preview_height_px = 120;
  host::run_prepare(o);
  const fs::path formed_path = d / "out" / "formed.obj";
  ASSERT_TRUE(fs::exists(formed_path));

  // formed.obj is in the box file's coordinates and units: the sheet inside the clamp frame
  // (240 x 260 mm less 10 mm on each side) spans 1100 x 1200 file units across x and z (its
  // clamped rim keeps the flat size), and its top lies on the box's top face, y = 100, within
  // 1 mm on the sheet (5 file units).
  sim::LoadOptions lo;
  lo.load_textures = false;
  const sim::Mesh formed = sim::load_model(formed_path.string(), lo);
  const sim::Bounds fb = sim::bounds(formed.V);
  EXPECT_NEAR(fb.size().x() * 1e3, 220 / 0.2, 1e-3 * 1100);
  EXPECT_NEAR(fb.size().z() * 1e3, 240 / 0.2, 1e-3 * 1200);
  EXPECT_GE(fb.max.y() * 1e3, 100 - 0.1);
  EXPECT_LE(fb.max.y() * 1e3, 100 + 5);

  // invert with the original model and the same placement: prepare's print, nearly pixel for pixel.
  sim::PlacementOptions place;
  place.up = "y";
  place.fit_m = 60e-3;
  host::PrintLayoutOptions po;
  po.dpi = 60;
  const host::LaidOutPrint again =
      host::invert_formed_file(formed_path.string(), o.model_path, place, sim::Params{}, po);
  const sim::Image first = sim::load_image((d / "out" / "print.png").string());
  // print.png is mirrored for the default transfer-paper process; the laid-out print is not.
  sim::Image second = again.print.image;
  sim::mirror_horizontally(second);
  ASSERT_EQ(first.width, second.width);
  ASSERT_EQ(first.height, second.height);
  long covered = 0, differ = 0;
  for (int i = 0; i < first.width * first.height; ++i) {
    const int row = i / first.width, col = i % first.width;  // the unmirrored pixel of mirrored i
    if (!again.print.covered[static_cast<size_t>(row) * first.width + (first.width - 1 - col)]) continue;
    ++covered;
    int worst = 0;
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, std::abs(int(first.rgb[3 * i + k]) - int(second.rgb[3 * i + k])));
    differ += worst > 16;
  }
  // The box's top and walls: 60 x 40 mm and more at 60 DPI is > 5000 pixels.
  EXPECT_GT(covered, 5000);
  EXPECT_LE(differ, covered / 1000) << differ << " of " << covered << " model pixels differ";

  // The same from the command line, as a user runs it.
  const std::string inv = (d / "inv.png").string();
  const host::test::CliRun ok = host::test::thermoform("invert --formed " + formed_path.string() + " --model " +
                                                       o.model_path + " --up y --fit-mm 60 --dpi 60 --out " + inv);
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const sim::Image third = sim::load_image(inv);
  ASSERT_EQ(third.rgb.size(), first.rgb.size());
  long cli_differ = 0;
  for (size_t i = 0; i < first.rgb.size(); ++i) cli_differ += std::abs(int(first.rgb[i]) - int(third.rgb[i])) > 16;
  EXPECT_LE(cli_differ, covered / 1000) << ok.output;
  const host::test::CliRun bad = host::test::thermoform("invert --formed " + formed_path.string() + " --model " +
                                                        o.model_path + " --dpi 60 --out " + inv);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("pass the --up and --fit-mm"), std::string::npos) << bad.output;

  // Without prepare's placement the sheet is 5 times too large for the model: one clear error.
  try {
    host::invert_formed_file(formed_path.string(), o.model_path, sim::PlacementOptions{}, sim::Params{}, po);
    FAIL() << "a formed.obj that does not line up with the model was accepted";
  } catch (const sim::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("formed.obj"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--fit-mm"), std::string::npos) << msg;
  }
  fs::remove_all(d);
}
