// print_output.hpp: libpng for a PNG with its DPI, cairo for the 1:1 PDF.
#include "tf/sim/print/print_output.hpp"

#include <cairo/cairo-pdf.h>
#include <cairo/cairo.h>
#include <png.h>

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
  png_set_compression_level(png, 3);  // prints are large: speed over the last few percent
  png_write_info(png, info);
  for (int y = 0; y < im.height; ++y)
    png_write_row(png, const_cast<png_bytep>(&im.rgb[static_cast<size_t>(y) * im.width * 3]));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(fp.get()) != 0) throw Error(path + ": writing the PNG failed (disk full?)");
}

double read_png_dpi(const std::string& path) {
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
  png_uint_32 xres = 0, yres = 0;
  int unit = 0;
  double dpi = 0;
  if (png_get_pHYs(png, info, &xres, &yres, &unit) && unit == PNG_RESOLUTION_METER) dpi = xres * 0.0254;
  png_destroy_read_struct(&png, &info, nullptr);
  return dpi;
}

void write_print_pdf(const Image& im, double dpi, double w_mm, double h_mm, const std::string& path) {
  if (im.empty()) throw Error(path + ": cannot write an empty print");
  if (!(dpi > 0 && w_mm > 0 && h_mm > 0)) throw Error(path + ": DPI and page size must be positive");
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

  cairo_surface_t* pdf = cairo_pdf_surface_create(path.c_str(), w_mm * pt_per_mm, h_mm * pt_per_mm);
  cairo_t* cr = cairo_create(pdf);
  // Image pixels are 25.4/dpi mm; centre the image on the page (the print's pixel grid is
  // centred on the sheet centre, see PrintGeometry).
  const double px_pt = 72.0 / dpi;
  cairo_translate(cr, 0.5 * (w_mm * pt_per_mm - im.width * px_pt), 0.5 * (h_mm * pt_per_mm - im.height * px_pt));
  cairo_scale(cr, px_pt, px_pt);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_show_page(cr);
  const cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  cairo_surface_finish(pdf);
  const cairo_status_t st2 = cairo_surface_status(pdf);
  cairo_surface_destroy(pdf);
  cairo_surface_destroy(img);
  if (st != CAIRO_STATUS_SUCCESS || st2 != CAIRO_STATUS_SUCCESS)
    throw Error(path + ": cairo could not write the PDF (" +
                cairo_status_to_string(st != CAIRO_STATUS_SUCCESS ? st : st2) + ")");
}

}  // namespace tf::sim
