// print_output.hpp: libpng for a PNG with its DPI, cairo for the 1:1 PDF.
#include "tf/sim/print/print_output.hpp"

#include <cairo/cairo-pdf.h>
#include <cairo/cairo.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "tf/sim/error.hpp"

namespace tf::sim {

void mirror_horizontally(Image& im) {
  for (int y = 0; y < im.height; ++y) {
    std::uint8_t* row = &im.rgb[static_cast<size_t>(y) * im.width * 3];
    for (int a = 0, b = im.width - 1; a < b; ++a, --b)
      for (int k = 0; k < 3; ++k) std::swap(row[3 * a + k], row[3 * b + k]);
  }
}

namespace {
struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
}  // namespace

void write_png_with_dpi(const Image& im, double dpi, const std::string& path) {
  if (im.empty() || im.rgb.size() != static_cast<size_t>(im.width) * im.height * 3)
    throw Error(path + ": cannot write an empty or inconsistent image");
  if (!(dpi > 0 && std::isfinite(dpi))) throw Error(path + ": DPI must be positive");
  std::unique_ptr<std::FILE, FileCloser> fp(std::fopen(path.c_str(), "wb"));
  if (!fp) throw Error(path + ": cannot open for writing (does the folder exist, is it writable?)");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_write_struct(&png, &info);
    throw Error(path + ": libpng could not start a PNG");
  }
  // libpng reports errors by longjmp: nothing with a destructor lives between here and the end.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw Error(path + ": writing the PNG failed (disk full?)");
  }
  png_init_io(png, fp.get());
  png_set_IHDR(png, info, im.width, im.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  const auto ppm = static_cast<png_uint_32>(std::lround(dpi / 0.0254));
  png_set_pHYs(png, info, ppm, ppm, PNG_RESOLUTION_METER);
  png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_set_compression_level(png, 3);  // prints are large: speed over the last few percent
  png_write_info(png, info);
  for (int y = 0; y < im.height; ++y)
    png_write_row(png, const_cast<png_bytep>(&im.rgb[static_cast<size_t>(y) * im.width * 3]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(fp.get()) != 0) throw Error(path + ": writing the PNG failed (disk full?)");
}

namespace {
// Reads a PNG's header chunks and hands them to `what`; throws naming the path.
template <typename F>
void with_png_info(const std::string& path, F&& what) {
  std::unique_ptr<std::FILE, FileCloser> fp(std::fopen(path.c_str(), "rb"));
  if (!fp) throw Error(path + ": cannot open");
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, fp.get()) != 8 || png_sig_cmp(sig, 0, 8)) throw Error(path + ": not a PNG file");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(path + ": libpng could not start reading");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw Error(path + ": corrupt PNG header");
  }
  png_init_io(png, fp.get());
  png_set_sig_bytes(png, 8);
  png_read_info(png, info);
  what(png, info);
  png_destroy_read_struct(&png, &info, nullptr);
}
}  // namespace

double read_png_dpi(const std::string& path) {
  double dpi = 0;
  with_png_info(path, [&](png_structp png, png_infop info) {
    png_uint_32 xres = 0, yres = 0;
    int unit = 0;
    if (png_get_pHYs(png, info, &xres, &yres, &unit) && unit == PNG_RESOLUTION_METER) dpi = xres * 0.0254;
  });
  return dpi;
}

bool read_png_is_srgb(const std::string& path) {
  bool srgb = false;
  with_png_info(path, [&](png_structp png, png_infop info) {
    int intent = 0;
    srgb = png_get_sRGB(png, info, &intent) != 0;
  });
  return srgb;
}

namespace {
// Ends the page, releases the context and the surface, and throws when cairo failed on the way.
void finish_pdf(cairo_t* cr, cairo_surface_t* pdf, const std::string& path) {
  cairo_show_page(cr);
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(pdf);
  const cairo_status_t st2 = cairo_surface_status(pdf);
  cairo_surface_destroy(pdf);
  if (st != CAIRO_STATUS_SUCCESS || st2 != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cairo could not write the PDF (" +
                cairo_status_to_string(st != CAIRO_STATUS_SUCCESS ? st : st2) + ")");
}

// Lines of text centred on x_mm, the first baseline at y_mm, font size size_mm (page mm units).
void draw_text_lines(cairo_t* cr, const std::vector<std::string>& lines, double x_mm, double y_mm, double size_mm) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_mm);
  cairo_set_source_rgb(cr, 0, 0, 0);
  for (size_t i = 0; i < lines.size(); ++i) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, lines[i].c_str(), &e);
    cairo_move_to(cr, x_mm - 0.5 * e.x_advance, y_mm + i * 1.35 * size_mm);
    cairo_show_text(cr, lines[i].c_str());
  }
}
}  // namespace

void write_print_pdf(const Image& im, double dpi, const PrintPdfLayout& L, const std::string& path) {
  if (im.empty()) throw Error(path + ": cannot write an empty print");
  if (!(dpi > 0 && L.sheet_width_mm > 0 && L.sheet_length_mm > 0 && L.margin_mm >= 0))
    throw Error(path + ": DPI and sheet size must be positive and the margin not negative");
  const double pt_per_mm = 72.0 / 25.4;
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, im.width, im.height);
  if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(img);
    throw Error(path + ": cairo cannot hold a " + std::to_string(im.width) + " x " + std::to_string(im.height) +
                " image (lower --dpi)");
  }
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int y = 0; y < im.height; ++y) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<size_t>(y) * stride);
    const std::uint8_t* src = &im.rgb[static_cast<size_t>(y) * im.width * 3];
    for (int x = 0; x < im.width; ++x)
      row[x] = (std::uint32_t(src[3 * x]) << 16) | (std::uint32_t(src[3 * x + 1]) << 8) | src[3 * x + 2];
  }
  cairo_surface_mark_dirty(img);

  const double m = L.margin_mm, sw = L.sheet_width_mm, sl = L.sheet_length_mm;
  cairo_surface_t* pdf = cairo_pdf_surface_create(path.c_str(), (sw + 2 * m) * pt_per_mm, (sl + 2 * m) * pt_per_mm);
  cairo_t* cr = cairo_create(pdf);
  cairo_scale(cr, pt_per_mm, pt_per_mm);  // from here on: page millimetres, y down

  // The image, 25.4/dpi mm a pixel, centred on the sheet (the print's pixel grid is centred on
  // the sheet centre, see PrintGeometry).
  cairo_save(cr);
  const double px_mm = 25.4 / dpi;
  cairo_translate(cr, m + 0.5 * (sw - im.width * px_mm), m + 0.5 * (sl - im.height * px_mm));
  cairo_scale(cr, px_mm, px_mm);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);

  // Crop marks: each sheet edge continued outward from the corners, starting kCropMarkGapMm
  // outside the sheet, so cutting along them leaves no mark on the sheet.
  const double len = std::min(kCropMarkLengthMm, m - kCropMarkGapMm - 0.5);
  if (len > 0) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, kCropMarkWidthMm);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    for (int sx : {-1, 1})
      for (int sy : {-1, 1}) {
        const double cx = m + 0.5 * sw + sx * 0.5 * sw, cy = m + 0.5 * sl + sy * 0.5 * sl;
        cairo_move_to(cr, cx + sx * kCropMarkGapMm, cy);
        cairo_line_to(cr, cx + sx * (kCropMarkGapMm + len), cy);
        cairo_move_to(cr, cx, cy + sy * kCropMarkGapMm);
        cairo_line_to(cr, cx, cy + sy * (kCropMarkGapMm + len));
      }
    cairo_stroke(cr);
  }
  // Margin text, as large as fits (at most 3 mm) between the crop marks' ends.
  auto font_for = [&](size_t n) { return n == 0 ? 0.0 : std::min(3.0, (m - 1.0) / (1.35 * n + 0.3)); };
  const double ft = font_for(L.top_text.size()), fb = font_for(L.bottom_text.size());
  if (ft > 0.8) draw_text_lines(cr, L.top_text, m + 0.5 * sw, 0.5 * m - 0.5 * 1.35 * ft * (L.top_text.size() - 1) + 0.35 * ft, ft);
  if (fb > 0.8)
    draw_text_lines(cr, L.bottom_text, m + 0.5 * sw,
                    m + sl + 0.5 * m - 0.5 * 1.35 * fb * (L.bottom_text.size() - 1) + 0.35 * fb, fb);

  cairo_surface_destroy(img);
  finish_pdf(cr, pdf, path);
}

void write_text_page_pdf(const std::string& title, const std::vector<std::string>& lines, const std::string& path) {
  const double pt_per_mm = 72.0 / 25.4, page_w = 210, page_h = 297, margin = 15;
  cairo_surface_t* pdf = cairo_pdf_surface_create(path.c_str(), page_w * pt_per_mm, page_h * pt_per_mm);
  cairo_t* cr = cairo_create(pdf);
  cairo_scale(cr, pt_per_mm, pt_per_mm);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
  cairo_set_font_size(cr, 6.0);
  cairo_move_to(cr, margin, margin + 6.0);
  cairo_show_text(cr, title.c_str());
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  // The font size at which the widest line fits the text width, and all lines the height.
  cairo_set_font_size(cr, 1.0);
  double widest = 1e-9;
  for (const std::string& l : lines) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, l.c_str(), &e);
    widest = std::max(widest, e.x_advance);
  }
  const double top = margin + 16.0;
  const double size = std::min({3.2, (page_w - 2 * margin) / widest,
                                (page_h - margin - top) / (1.45 * std::max<size_t>(lines.size(), 1))});
  cairo_set_font_size(cr, size);
  for (size_t i = 0; i < lines.size(); ++i) {
    cairo_move_to(cr, margin, top + i * 1.45 * size);
    cairo_show_text(cr, lines[i].c_str());
  }
  finish_pdf(cr, pdf, path);
}

}  // namespace tf::sim
