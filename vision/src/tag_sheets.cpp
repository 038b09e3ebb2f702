// tag_sheets.hpp: frame tags and the calibration board, laid out and drawn for printing at 1:1.
// The frame's tags reuse the sheet's band layout (registration_tags.cpp): the same corners and
// spacing rule, on a virtual sheet just large enough that the band runs around the opening.
#include "tf/vision/tag_sheets.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "tf/sim/error.hpp"
#include "tf/sim/print/print_output.hpp"

namespace tf::vision {

namespace {
constexpr double kTotalOverBlack = 10.0 / 8.0;  // tag36h11: white border module around the 8-module black square
}

SheetRect frame_opening(const FrameTemplateOptions& o) {
  return {-o.sheet_width_mm / 2 + o.clamp_overlap_mm, -o.sheet_length_mm / 2 + o.clamp_overlap_mm,
          o.sheet_width_mm / 2 - o.clamp_overlap_mm, o.sheet_length_mm / 2 - o.clamp_overlap_mm};
}

TagLayout layout_frame_tags(const FrameTemplateOptions& o) {
  const SheetRect open = frame_opening(o);
  if (open.width() <= 0 || open.height() <= 0)
    throw sim::Error("frame template: a clamp overlap of " + std::to_string(o.clamp_overlap_mm) + " mm leaves no opening in a " +
                     std::to_string(o.sheet_width_mm) + " x " + std::to_string(o.sheet_length_mm) + " mm sheet");
  if (!(o.tag_size_mm > 0) || o.gap_mm < 0) throw sim::Error("frame template: --tag-size-mm must be > 0 and --gap-mm >= 0");
  // Band centre line at opening + gap + half a tag; layout_registration_tags puts its centre
  // line at (virtual sheet edge) - gap - half a tag when clamp_overlap is 0.
  const double half_total = 0.5 * o.tag_size_mm * kTotalOverBlack;
  const double grow = 2 * (o.gap_mm + half_total);
  TagLayoutOptions band;
  band.size_mm = o.tag_size_mm;
  band.clamp_overlap_mm = 0;
  band.gap_mm = o.gap_mm;
  band.max_spacing_mm = o.max_spacing_mm;
  auto tags = layout_registration_tags(open.width() + 2 * grow, open.height() + 2 * grow, band);
  TagLayout layout;
  layout.source = "frame template";
  for (auto& t : tags) {
    t.id += o.first_id;
    t.z_mm = o.z_mm;
    if (t.id >= 587) throw sim::Error("frame template: ids run past tag36h11's 586: lower --first-id or raise --spacing-mm");
    layout.tags.push_back(t);
  }
  return layout;
}

TagLayout layout_calibration_board(const BoardOptions& o) {
  if (o.cols < 2 || o.rows < 2 || !(o.tag_size_mm > 0) || o.spacing_mm < o.tag_size_mm * kTotalOverBlack)
    throw sim::Error("calibration board: needs at least 2 x 2 tags, spaced at least 1.25 tag sizes apart");
  if (o.first_id < 0 || o.first_id + o.cols * o.rows > 587) throw sim::Error("calibration board: ids run past tag36h11's 586");
  TagLayout b;
  b.source = "calibration board";
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c)
      b.tags.push_back({o.first_id + r * o.cols + c,
                        {(c - 0.5 * (o.cols - 1)) * o.spacing_mm, (0.5 * (o.rows - 1) - r) * o.spacing_mm},
                        o.tag_size_mm, 0.0});
  return b;
}

sim::Image draw_tag_page(const TagLayout& layout, double w, double h, double dpi, bool labels) {
  const auto g = sim::PrintGeometry::for_sheet(w, h, dpi);
  sim::Image page;
  page.width = g.width_px;
  page.height = g.height_px;
  page.rgb.assign(static_cast<size_t>(page.width) * page.height * 3, 255);
  for (const auto& t : layout.tags) {
    const double half = 0.5 * t.size_mm * kTotalOverBlack;
    if (std::abs(t.center_mm.x()) + half > w / 2 || std::abs(t.center_mm.y()) + half > h / 2)
      throw sim::Error("tag " + std::to_string(t.id) + " does not fit on a " + std::to_string(w) + " x " + std::to_string(h) + " mm page");
  }
  draw_registration_tags(page, g, layout.tags);
  if (labels) {
    cv::Mat m(page.height, page.width, CV_8UC3, page.rgb.data());
    for (const auto& t : layout.tags) {
      const Eigen::Vector2d p = g.pixel_of_mm(t.center_mm + Eigen::Vector2d(-0.5 * t.size_mm * kTotalOverBlack, -0.5 * t.size_mm * kTotalOverBlack - 3));
      cv::putText(m, std::to_string(t.id), cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())), cv::FONT_HERSHEY_SIMPLEX,
                  dpi / 300.0 * 0.8, cv::Scalar(0, 0, 0), std::max(1, static_cast<int>(dpi / 150)), cv::LINE_AA);
    }
  }
  return page;
}

sim::Image draw_frame_tag_labels(const TagLayout& frame, double dpi) {
  // A grid of cells, each a tag and its caption beneath.
  double size = 0;
  for (const auto& t : frame.tags) size = std::max(size, t.size_mm);
  const double cell_w = std::max(60.0, size * kTotalOverBlack + 10), cell_h = size * kTotalOverBlack + 14;
  const int cols = static_cast<int>((kA4WidthMm - 20) / cell_w), rows = static_cast<int>((kA4HeightMm - 20) / cell_h);
  if (static_cast<int>(frame.tags.size()) > cols * rows)
    throw sim::Error("frame template: " + std::to_string(frame.tags.size()) + " tags do not fit on one A4 page (" +
                     std::to_string(cols * rows) + " do): raise --spacing-mm or lower --tag-size-mm");
  TagLayout grid;
  std::vector<std::string> captions;
  for (size_t i = 0; i < frame.tags.size(); ++i) {
    RegistrationTag t = frame.tags[i];
    const int c = static_cast<int>(i) % cols, r = static_cast<int>(i) / cols;
    t.center_mm = {-kA4WidthMm / 2 + 10 + (c + 0.5) * cell_w, kA4HeightMm / 2 - 10 - r * cell_h - 0.5 * size * kTotalOverBlack};
    grid.tags.push_back(t);
    char buf[96];
    std::snprintf(buf, sizeof buf, "id %d  x %.2f  y %.2f  z %.1f mm", frame.tags[i].id, frame.tags[i].center_mm.x(),
                  frame.tags[i].center_mm.y(), frame.tags[i].z_mm);
    captions.push_back(buf);
  }
  sim::Image page = draw_tag_page(grid, kA4WidthMm, kA4HeightMm, dpi, false);
  const auto g = sim::PrintGeometry::for_sheet(kA4WidthMm, kA4HeightMm, dpi);
  cv::Mat m(page.height, page.width, CV_8UC3, page.rgb.data());
  // Which way up: the tag's printed top edge faces away from the operator (+y), as on the sheet.
  const Eigen::Vector2d head = g.pixel_of_mm({-kA4WidthMm / 2 + 10, kA4HeightMm / 2 - 6});
  cv::putText(m, "Cut out, stick each with its centre at x, y (mm) and the top edge away from the operator; z: height above the sheet",
              cv::Point(static_cast<int>(head.x()), static_cast<int>(head.y())), cv::FONT_HERSHEY_SIMPLEX, dpi / 300.0 * 0.7,
              cv::Scalar(0, 0, 0), std::max(1, static_cast<int>(dpi / 200)), cv::LINE_AA);
  for (size_t i = 0; i < grid.tags.size(); ++i) {
    const auto& t = grid.tags[i];
    const Eigen::Vector2d p = g.pixel_of_mm(t.center_mm + Eigen::Vector2d(-cell_w / 2 + 2, -0.5 * t.size_mm * kTotalOverBlack - 5));
    cv::putText(m, captions[i], cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())), cv::FONT_HERSHEY_SIMPLEX,
                dpi / 300.0 * 0.75, cv::Scalar(0, 0, 0), std::max(1, static_cast<int>(dpi / 200)), cv::LINE_AA);
  }
  return page;
}

void write_tag_page(const sim::Image& page, double dpi, double w, double h, const std::string& png, const std::string& pdf) {
  if (!png.empty()) sim::write_png_with_dpi(page, dpi, png);
  if (!pdf.empty()) {
    sim::PrintPdfLayout layout;  // the page is the image: no margin around it
    layout.sheet_width_mm = w;
    layout.sheet_length_mm = h;
    layout.margin_mm = 0;
    sim::write_print_pdf(page, dpi, layout, pdf);
  }
}

}  // namespace tf::vision
