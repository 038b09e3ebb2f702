// prepare_print.hpp: inversion, marks, tags and the print files.
#include "tf/host/prepare_print.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "tf/sim/error.hpp"
#include "tf/sim/print/print_output.hpp"

namespace tf::host {

namespace {

// Fills the sheet rectangle [x0,x1] x [y0,y1] (mm) with a grey level.
void fill_rect_mm(sim::Image& im, const sim::PrintGeometry& g, double x0, double y0, double x1, double y1,
                  std::uint8_t level) {
  const Eigen::Vector2d a = g.pixel_of_mm({x0, y1}), b = g.pixel_of_mm({x1, y0});
  // At least one pixel wide, so thin marks survive any DPI.
  int c0 = static_cast<int>(std::floor(a.x())), c1 = std::max(c0, static_cast<int>(std::ceil(b.x())) - 1);
  int r0 = static_cast<int>(std::floor(a.y())), r1 = std::max(r0, static_cast<int>(std::ceil(b.y())) - 1);
  c0 = std::max(c0, 0);
  r0 = std::max(r0, 0);
  c1 = std::min(c1, g.width_px - 1);
  r1 = std::min(r1, g.height_px - 1);
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) {
      std::uint8_t* p = &im.rgb[(static_cast<size_t>(r) * im.width + c) * 3];
      p[0] = p[1] = p[2] = level;
    }
}

constexpr double kMarkWidthMm = 0.3;
constexpr double kCropMarkLengthMm = 6.0;

// The clamp frame's inner edge as a thin grey rectangle, and L-shaped crop marks at the four
// sheet corners (the print is exactly the sheet: cut the paper along them).
void draw_marks(sim::Image& im, const sim::PrintGeometry& g, const vision::SheetRect& clamp) {
  const double w = kMarkWidthMm, h = 0.5 * w;
  fill_rect_mm(im, g, clamp.x0 - h, clamp.y0 - h, clamp.x1 + h, clamp.y0 + h, 128);
  fill_rect_mm(im, g, clamp.x0 - h, clamp.y1 - h, clamp.x1 + h, clamp.y1 + h, 128);
  fill_rect_mm(im, g, clamp.x0 - h, clamp.y0 - h, clamp.x0 + h, clamp.y1 + h, 128);
  fill_rect_mm(im, g, clamp.x1 - h, clamp.y0 - h, clamp.x1 + h, clamp.y1 + h, 128);
  const double X = 0.5 * g.sheet_width_mm, Y = 0.5 * g.sheet_length_mm, L = kCropMarkLengthMm;
  for (int sx : {-1, 1})
    for (int sy : {-1, 1}) {
      const double cx = sx * X, cy = sy * Y;
      fill_rect_mm(im, g, std::min(cx, cx - sx * L), std::min(cy, cy - sy * w), std::max(cx, cx - sx * L),
                   std::max(cy, cy - sy * w), 0);
      fill_rect_mm(im, g, std::min(cx, cx - sx * w), std::min(cy, cy - sy * L), std::max(cx, cx - sx * w),
                   std::max(cy, cy - sy * L), 0);
    }
}

}  // namespace

vision::TagLayoutOptions tag_options(const sim::Params& params, const PrintLayoutOptions& o) {
  vision::TagLayoutOptions t;
  t.size_mm = o.tag_size_mm;
  t.clamp_overlap_mm = params.clamp_overlap_mm;
  return t;
}

Eigen::Vector3d parse_colour(const std::string& text, const std::string& flag) {
  auto bad = [&]() {
    return sim::Error(flag + " '" + text + "': give a colour as #RRGGBB or R,G,B with values 0-255");
  };
  Eigen::Vector3d c;
  if (text.size() == 7 && text[0] == '#') {
    for (int k = 0; k < 3; ++k) {
      const std::string h = text.substr(1 + 2 * k, 2);
      if (h.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) throw bad();
      c(k) = std::stoi(h, nullptr, 16) / 255.0;
    }
    return c;
  }
  std::stringstream ss(text);
  std::string part;
  int k = 0;
  while (std::getline(ss, part, ',')) {
    if (k >= 3 || part.empty() || part.find_first_not_of("0123456789 ") != std::string::npos) throw bad();
    const int v = std::stoi(part);
    if (v > 255) throw bad();
    c(k++) = v / 255.0;
  }
  if (k != 3) throw bad();
  return c;
}

LaidOutPrint lay_out_print(const sim::SheetCorrespondence& sheet, const sim::Mesh& model, const sim::Params& params,
                           const PrintLayoutOptions& o, const sim::ProgressFn& progress) {
  LaidOutPrint out;
  const vision::TagLayoutOptions topt = tag_options(params, o);
  out.forming_area = vision::forming_area(params.sheet_width_mm, params.sheet_length_mm, topt);
  if (o.tags) out.tags = vision::layout_registration_tags(params.sheet_width_mm, params.sheet_length_mm, topt);
  sim::InversionOptions io;
  io.dpi = o.dpi;
  io.max_gap_mm = o.max_gap_mm;
  io.background_rgb = o.background_rgb;
  out.print = sim::invert_to_print(sheet, model, params.sheet_width_mm, params.sheet_length_mm, io, progress);
  out.warnings = out.print.report.warnings;
  const sim::PrintGeometry& g = out.print.geometry;

  // Model pixels outside the forming area would be overdrawn by tags or lie under the clamp.
  long outside = 0;
  for (int r = 0; r < g.height_px; ++r)
    for (int c = 0; c < g.width_px; ++c)
      if (out.print.covered[static_cast<size_t>(r) * g.width_px + c] && !out.forming_area.contains(g.pixel_centre_mm(c, r)))
        ++outside;
  if (outside > 0) {
    std::ostringstream w;
    w.precision(1);
    w << std::fixed << "the model's print reaches " << outside * g.pixel_mm() * g.pixel_mm()
      << " mm^2 beyond the forming area (the tag band and the clamp frame): tags and marks are drawn over it";
    out.warnings.push_back(w.str());
  }
  if (o.marks) draw_marks(out.print.image, g, vision::visible_area(params.sheet_width_mm, params.sheet_length_mm, topt));
  if (o.tags) vision::draw_registration_tags(out.print.image, g, out.tags);
  return out;
}

void write_print_files(const LaidOutPrint& p, const sim::Params& params, const PrintLayoutOptions& o,
                       const std::string& png_path, const std::string& pdf_path, const std::string& registration_path) {
  const sim::Image* image = &p.print.image;
  sim::Image mirrored;
  if (o.mirror) {
    mirrored = p.print.image;
    sim::mirror_horizontally(mirrored);
    image = &mirrored;
  }
  if (!png_path.empty()) sim::write_png_with_dpi(*image, p.print.geometry.dpi, png_path);
  if (!pdf_path.empty())
    sim::write_print_pdf(*image, p.print.geometry.dpi, params.sheet_width_mm, params.sheet_length_mm, pdf_path);
  if (!registration_path.empty()) {
    std::ofstream f(registration_path);
    f << vision::registration_json(p.tags, params.sheet_width_mm, params.sheet_length_mm, o.mirror);
    if (!f) throw sim::Error(registration_path + ": cannot write (is the folder writable?)");
  }
}

}  // namespace tf::host
