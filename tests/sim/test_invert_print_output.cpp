// The print files: the PNG carries its DPI (read back through libpng) and its pixels (read
// back through the project's image loader), the PDF page is the sheet size in points, and
// mirroring swaps columns exactly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <unistd.h>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/print/print_output.hpp"

using namespace tf::sim;
namespace fs = std::filesystem;

namespace {
Image ramp(int w, int h) {
  Image im;
  im.width = w;
  im.height = h;
  im.rgb.resize(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &im.rgb[(static_cast<size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x);
      p[1] = static_cast<std::uint8_t>(y);
      p[2] = static_cast<std::uint8_t>(x ^ y);
    }
  return im;
}
fs::path temp_dir() {
  fs::path d = fs::temp_directory_path() / ("tf_print_output_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(PrintOutput, PngCarriesDpiAndPixels) {
  const fs::path d = temp_dir();
  const Image im = ramp(37, 21);
  for (double dpi : {72.0, 300.0, 600.0}) {
    const std::string p = (d / "print.png").string();
    write_png_with_dpi(im, dpi, p);
    // pHYs stores whole pixels per metre: 300 dpi = 11811 px/m = 299.9994 dpi.
    EXPECT_NEAR(read_png_dpi(p), dpi, 0.013);  // within 0.5 px/m
    const Image back = load_image(p);
    ASSERT_EQ(back.width, 37);
    ASSERT_EQ(back.height, 21);
    EXPECT_EQ(back.rgb, im.rgb);
  }
  fs::remove_all(d);
}

TEST(PrintOutput, MirrorSwapsColumns) {
  Image im = ramp(5, 3);
  const Image orig = im;
  mirror_horizontally(im);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(im.rgb[(y * 5 + x) * 3 + k], orig.rgb[(y * 5 + (4 - x)) * 3 + k]);
  mirror_horizontally(im);
  EXPECT_EQ(im.rgb, orig.rgb);
}

TEST(PrintOutput, PdfPageIsTheSheetInPoints) {
  const fs::path d = temp_dir();
  const std::string p = (d / "print.pdf").string();
  write_print_pdf(ramp(240, 260), 25.4, 240, 260, p);  // 1 px = 1 mm
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string pdf = ss.str();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pdf, m, std::regex(R"(/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+)\s*\])")));
  EXPECT_NEAR(std::stod(m[1]), 240 / 25.4 * 72, 0.01);
  EXPECT_NEAR(std::stod(m[2]), 260 / 25.4 * 72, 0.01);
  EXPECT_NE(pdf.find("/Subtype /Image"), std::string::npos);
  fs::remove_all(d);
}

TEST(PrintOutput, UnwritablePathsAreErrorsNamingThePath) {
  try {
    write_png_with_dpi(ramp(4, 4), 300, "/nonexistent-dir/print.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/print.png"), std::string::npos);
  }
  EXPECT_THROW(write_print_pdf(ramp(4, 4), 300, 240, 260, "/nonexistent-dir/print.pdf"), Error);
  EXPECT_THROW(write_png_with_dpi(Image{}, 300, "/tmp/x.png"), Error);
  EXPECT_THROW(read_png_dpi("/nonexistent-dir/print.png"), Error);
}
