// Clear windows (paper figure 12): model surface of a clear material, or texture alpha below one
// half, is left unprinted. A flat plate under a flat sheet, so the expected clear area is the
// window's own area on the model (a rectangle aligned with the model's grid, or the half of the
// texture whose alpha is 0); the print must leave exactly those pixels white, area within 1 %.
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "invert_test_support.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/print/invert.hpp"
#include "tf/sim/print/texture_alpha.hpp"

using namespace tf::sim;

namespace {

constexpr double kPlateHalf = 50, kPlateZ = 3;  // a 100 x 100 mm plate 3 mm high
// The window: [-20, 10] x [-10, 10] mm, on the plate's 2 mm grid lines: 600 mm^2.
constexpr double kWx0 = -20, kWx1 = 10, kWy0 = -10, kWy1 = 10;

Mesh windowed_plate() {
  Mesh m = height_field(kPlateHalf, 50, [](double, double) { return kPlateZ; }, checker(100, 10));
  m.materials.push_back(material("glass", {0.9, 0.9, 1.0}, -1, ""));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += m.V.row(m.F(f, k)).transpose() * 1e3 / 3.0;
    if (c.x() > kWx0 && c.x() < kWx1 && c.y() > kWy0 && c.y() < kWy1) m.face_material(f) = 1;
  }
  return m;
}

SheetCorrespondence sheet_on_plate() {
  return sheet_grid(4.0, [](const Eigen::Vector2d& p) { return Eigen::Vector3d(p.x(), p.y(), kPlateZ + 0.5); });
}

bool white(const PrintImage& p, size_t i) {
  return p.image.rgb[3 * i] == 255 && p.image.rgb[3 * i + 1] == 255 && p.image.rgb[3 * i + 2] == 255;
}

// An RGBA PNG through libpng: the project's image loader keeps RGB only, so this is how a
// texture with alpha reaches a test.
void write_rgba_png(const std::string& path, int w, int h, const std::vector<std::uint8_t>& rgba) {
  std::FILE* fp = std::fopen(path.c_str(), "wb");
  ASSERT_NE(fp, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, fp);
  png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_RGBA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < h; ++y) png_write_row(png, const_cast<png_bytep>(&rgba[static_cast<size_t>(y) * w * 4]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

}  // namespace

TEST(ClearWindows, ClearMaterialLeavesExactlyItsPixelsUnprinted) {
  const Mesh model = windowed_plate();
  InversionOptions o;
  o.dpi = 200;
  o.clear_materials = {"glass"};
  const PrintImage p = invert_to_print(sheet_on_plate(), model, kSheetW, kSheetL, o);
  const double window = (kWx1 - kWx0) * (kWy1 - kWy0);
  EXPECT_NEAR(p.report.clear_print_area_mm2, window, 0.01 * window);
  EXPECT_NEAR(p.report.clear_model_area_mm2, window, 1e-6 * window);
  const PrintGeometry& g = p.geometry;
  long inside = 0, clear_inside = 0, clear_outside = 0;
  for (int r = 0; r < g.height_px; ++r)
    for (int c = 0; c < g.width_px; ++c) {
      const size_t i = static_cast<size_t>(r) * g.width_px + c;
      const Eigen::Vector2d q = g.pixel_centre_mm(c, r);
      // Pixels more than one pixel away from the window's edge: clear exactly inside it.
      const double m = g.pixel_mm();
      const bool in = q.x() > kWx0 + m && q.x() < kWx1 - m && q.y() > kWy0 + m && q.y() < kWy1 - m;
      const bool out = q.x() < kWx0 - m || q.x() > kWx1 + m || q.y() < kWy0 - m || q.y() > kWy1 + m;
      if (p.clear[i]) {
        EXPECT_TRUE(white(p, i)) << "a clear pixel carries toner at " << c << "," << r;
        EXPECT_TRUE(p.covered[i]);
      }
      inside += in;
      clear_inside += in && p.clear[i];
      clear_outside += out && p.clear[i];
    }
  EXPECT_EQ(clear_inside, inside);
  EXPECT_EQ(clear_outside, 0);
  // Without the flag the window prints its material colour.
  InversionOptions plain = o;
  plain.clear_materials.clear();
  const PrintImage q = invert_to_print(sheet_on_plate(), model, kSheetW, kSheetL, plain);
  EXPECT_EQ(q.report.clear_print_area_mm2, 0.0);
  const Eigen::Vector2d centre = g.pixel_of_mm({0.5 * (kWx0 + kWx1), 0.5 * (kWy0 + kWy1)});
  const size_t ci = static_cast<size_t>(centre.y()) * g.width_px + static_cast<size_t>(centre.x());
  EXPECT_EQ(q.image.rgb[3 * ci], std::lround(0.9 * 255));
  EXPECT_EQ(q.image.rgb[3 * ci + 2], 255);
}

TEST(ClearWindows, UnknownClearMaterialNamesTheModelsMaterials) {
  InversionOptions o;
  o.clear_materials = {"windscreen"};
  try {
    invert_to_print(sheet_on_plate(), windowed_plate(), kSheetW, kSheetL, o);
    FAIL();
  } catch (const Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("'windscreen'"), std::string::npos) << w;
    EXPECT_NE(w.find("'glass'"), std::string::npos) << w;
    EXPECT_NE(w.find("'checker'"), std::string::npos) << w;
  }
}

TEST(ClearWindows, TextureAlphaBelowOneHalfIsClear) {
  // Texture 100 x 100 px over the plate: alpha 0 in the left 40 columns (u < 0.4, x < -10 mm),
  // 100 (below one half) in the next 20, 200 (above) in the rest: clear where x < 10 mm.
  const int w = 100, h = 100;
  std::vector<std::uint8_t> rgba(static_cast<size_t>(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &rgba[(static_cast<size_t>(y) * w + x) * 4];
      p[0] = 40;
      p[1] = 90;
      p[2] = 160;
      p[3] = x < 40 ? 0 : x < 60 ? 100 : 200;
    }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("tf_windows_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "tex.png").string();
  write_rgba_png(file, w, h, rgba);

  Image tex;
  tex.width = w;
  tex.height = h;
  for (size_t i = 0; i < static_cast<size_t>(w) * h; ++i)
    for (int k = 0; k < 3; ++k) tex.rgb.push_back(rgba[4 * i + k]);
  Mesh model = height_field(kPlateHalf, 50, [](double, double) { return kPlateZ; }, tex);
  model.materials[0].texture_file = file;
  const std::vector<AlphaChannel> alpha = load_texture_alpha(model);
  ASSERT_EQ(alpha.size(), 1u);
  ASSERT_EQ(alpha[0].size(), static_cast<size_t>(w) * h);
  EXPECT_EQ(alpha[0][5], 0);
  EXPECT_EQ(alpha[0][50], 100);
  EXPECT_EQ(alpha[0][99 * w + 99], 200);

  InversionOptions o;
  o.dpi = 200;
  o.texture_alpha = alpha;
  const PrintImage p = invert_to_print(sheet_on_plate(), model, kSheetW, kSheetL, o);
  // Bilinear alpha crosses one half between texel columns 59 and 60 (100 -> 200 crosses 127.5
  // at 0.275 of the way): x = -50 + (59.5 + 0.275) mm.
  const double edge_x = -50 + 59.5 + 0.275;
  const double expected = (edge_x + kPlateHalf) * 2 * kPlateHalf;
  EXPECT_NEAR(p.report.clear_print_area_mm2, expected, 0.01 * expected);
  // An opaque texture (alpha 255 everywhere) gives no alpha channel at all.
  for (size_t i = 0; i < rgba.size(); i += 4) rgba[i + 3] = 255;
  write_rgba_png(file, w, h, rgba);
  EXPECT_TRUE(load_texture_alpha(model)[0].empty());
  std::filesystem::remove_all(dir);
}
