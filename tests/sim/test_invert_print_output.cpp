// The print files: the PNG carries its DPI (read back through libpng) and its pixels (read
// back through the project's image loader), the PDF page is the sheet size in points, and
// mirroring swaps columns exactly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <unistd.h>
#include <zlib.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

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
PrintPdfLayout pdf_layout(double w, double l) {
  PrintPdfLayout L;
  L.sheet_width_mm = w;
  L.sheet_length_mm = l;
  return L;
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

// The page's drawing operators, all content streams inflated (cairo deflates them).
std::string pdf_operators(const std::string& pdf) {
  std::string out;
  size_t pos = 0;
  while ((pos = pdf.find("stream", pos)) != std::string::npos) {
    if (pos >= 3 && pdf.compare(pos - 3, 3, "end") == 0) {
      pos += 6;
      continue;
    }
    size_t start = pos + 6;
    if (pdf[start] == '\r') ++start;
    if (pdf[start] == '\n') ++start;
    const size_t end = pdf.find("endstream", start);
    if (end == std::string::npos) break;
    std::vector<unsigned char> buf(1 << 22);
    uLongf n = buf.size();
    if (uncompress(buf.data(), &n, reinterpret_cast<const Bytef*>(pdf.data() + start), end - start) == Z_OK) {
      const std::string text(buf.begin(), buf.begin() + static_cast<long>(n));
      if (text.find(" cm") != std::string::npos && text.find("Do") != std::string::npos) out += text + "\n";
    }
    pos = end + 9;
  }
  return out;
}

TEST(PrintOutput, PdfPageIsTheSheetAndItsMarginAtOneToOne) {
  const fs::path d = temp_dir();
  const std::string p = (d / "print.pdf").string();
  PrintPdfLayout L;
  L.sheet_width_mm = 240;
  L.sheet_length_mm = 260;
  L.top_text = {"top line"};
  L.bottom_text = {"bottom line", "second"};
  // 300 DPI, the print's own pixel count for this sheet (PrintGeometry rounds to whole pixels).
  const int wpx = static_cast<int>(std::lround(240 / 25.4 * 300)), hpx = static_cast<int>(std::lround(260 / 25.4 * 300));
  write_print_pdf(ramp(wpx, hpx), 300, L, p);
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string pdf = ss.str();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(pdf, m, std::regex(R"(/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+)\s*\])")));
  const double pt = 72 / 25.4;
  EXPECT_NEAR(std::stod(m[1]) / pt, 240 + 2 * L.margin_mm, 0.01);
  EXPECT_NEAR(std::stod(m[2]) / pt, 260 + 2 * L.margin_mm, 0.01);
  EXPECT_NE(pdf.find("/Subtype /Image"), std::string::npos);
  // The image's placement: cairo first flips the page (y down), then sets the image's matrix
  // just before its Do; together they map the unit square onto the image's rectangle on the
  // page (PDF: y up from the bottom). It must be the sheet, inside the margin, to 0.1 mm: that
  // is what "print at 100 %" reproduces.
  const std::string ops = pdf_operators(pdf);
  const std::string num = R"(([-0-9.]+)\s+)";
  std::smatch outer, c;
  ASSERT_TRUE(std::regex_search(ops, outer, std::regex(num + num + num + num + num + num + "cm")));
  ASSERT_TRUE(std::regex_search(ops, c, std::regex(num + num + num + num + num + num + R"(cm\s*(/\w+ gs\s*)?/\w+ Do)")))
      << ops.substr(0, 2000);
  auto matrix = [](const std::smatch& s) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();  // row-vector convention: [x y 1] * m
    m << std::stod(s[1]), std::stod(s[2]), 0, std::stod(s[3]), std::stod(s[4]), 0, std::stod(s[5]), std::stod(s[6]), 1;
    return m;
  };
  const Eigen::Matrix3d M = matrix(c) * matrix(outer);
  const Eigen::RowVector3d p0 = Eigen::RowVector3d(0, 0, 1) * M, p1 = Eigen::RowVector3d(1, 1, 1) * M;
  const double w_mm = std::abs(p1.x() - p0.x()) / pt, h_mm = std::abs(p1.y() - p0.y()) / pt;
  const double x0 = std::min(p0.x(), p1.x()) / pt, y0 = std::min(p0.y(), p1.y()) / pt;
  // The margin text is there, as text.
  EXPECT_NE(ops.find("(top line)Tj"), std::string::npos);
  EXPECT_NE(ops.find("(bottom line)Tj"), std::string::npos);
  // The image is whole pixels: 2835 px at 300 DPI are 240.03 mm, centred on the sheet.
  EXPECT_NEAR(w_mm, wpx * 25.4 / 300, 0.1);
  EXPECT_NEAR(h_mm, hpx * 25.4 / 300, 0.1);
  EXPECT_NEAR(w_mm, 240, 0.1);
  EXPECT_NEAR(h_mm, 260, 0.1);
  EXPECT_NEAR(x0 + 0.5 * w_mm, L.margin_mm + 120, 0.1);
  EXPECT_NEAR(y0 + 0.5 * h_mm, L.margin_mm + 130, 0.1);
  fs::remove_all(d);
}

TEST(PrintOutput, UnwritablePathsAreErrorsNamingThePath) {
  try {
    write_png_with_dpi(ramp(4, 4), 300, "/nonexistent-dir/print.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/print.png"), std::string::npos);
  }
  EXPECT_THROW(write_print_pdf(ramp(4, 4), 300, pdf_layout(240, 260), "/nonexistent-dir/print.pdf"), Error);
  EXPECT_THROW(write_png_with_dpi(Image{}, 300, "/tmp/x.png"), Error);
  EXPECT_THROW(read_png_dpi("/nonexistent-dir/print.png"), Error);
}
