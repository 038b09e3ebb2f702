// thermoform frame-template: the clamp frame's AprilTags to print at 1:1 and stick on, with
// frame.json giving where each goes (docs/registration.md).
#include <fstream>
#include <iostream>
#include <memory>

#include "tf/host/command.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/params.hpp"
#include "tf/vision/tag_sheets.hpp"

namespace {

struct FrameArgs {
  std::string out, pdf, png, params;
  double z_mm = 5, tag_size_mm = 10, gap_mm = 3, spacing_mm = 60, dpi = 600;
  int first_id = tf::vision::kFirstMachineTagId;
};

tf::host::CommandRegistrar reg{
    "frame-template", "The clamp frame's AprilTags (ids from 100) as 1:1 labels to print, and their frame.json",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<FrameArgs>();
      cmd.add_option("--out", a->out, "frame.json to write")->required();
      cmd.add_option("--pdf", a->pdf, "the labels on one A4 page, to print at 100 % (default: OUT with .pdf)");
      cmd.add_option("--png", a->png, "the same page as PNG (DPI in the file)");
      cmd.add_option("--params", a->params, "PARAMS.json: the sheet's size and clamp overlap (default: the defaults)");
      cmd.add_option("--z-mm", a->z_mm, "height of the frame's top face above the sheet plane, mm (default 5): measure it");
      cmd.add_option("--tag-size-mm", a->tag_size_mm, "edge of each tag's black square, mm (default 10)");
      cmd.add_option("--gap-mm", a->gap_mm, "from the frame's inner edge to the tags' white border, mm (default 3)");
      cmd.add_option("--spacing-mm", a->spacing_mm, "at most this far between neighbouring tags, mm (default 60)");
      cmd.add_option("--first-id", a->first_id, "first tag id (default 100; the sheet's tags use 0-99)");
      cmd.add_option("--dpi", a->dpi, "print resolution (default 600)");
      return [a]() {
        const tf::sim::Params params = a->params.empty() ? tf::sim::Params{} : tf::sim::load_params(a->params);
        if (a->first_id < tf::vision::kFirstMachineTagId)
          throw tf::sim::Error("--first-id " + std::to_string(a->first_id) + ": ids below 100 belong to the sheet's tags");
        tf::vision::FrameTemplateOptions o;
        o.sheet_width_mm = params.sheet_width_mm;
        o.sheet_length_mm = params.sheet_length_mm;
        o.clamp_overlap_mm = params.clamp_overlap_mm;
        o.tag_size_mm = a->tag_size_mm;
        o.gap_mm = a->gap_mm;
        o.max_spacing_mm = a->spacing_mm;
        o.z_mm = a->z_mm;
        o.first_id = a->first_id;
        auto layout = tf::vision::layout_frame_tags(o);
        {
          std::ofstream out(a->out);
          out << tf::vision::tag_layout_json(layout);
          if (!out) throw tf::sim::Error(a->out + ": cannot write");
        }
        std::string pdf = a->pdf;
        if (pdf.empty()) {
          pdf = a->out;
          const auto dot = pdf.rfind('.');
          pdf = (dot == std::string::npos ? pdf : pdf.substr(0, dot)) + ".pdf";
        }
        const auto page = tf::vision::draw_frame_tag_labels(layout, a->dpi);
        tf::vision::write_tag_page(page, a->dpi, tf::vision::kA4WidthMm, tf::vision::kA4HeightMm, a->png, pdf);
        const auto open = tf::vision::frame_opening(o);
        std::cout << "frame-template: " << layout.tags.size() << " tags (ids " << layout.tags.front().id << "-"
                  << layout.tags.back().id << ") around the " << open.width() << " x " << open.height()
                  << " mm opening, " << a->z_mm << " mm above the sheet; wrote " << a->out << " and " << pdf
                  << "\nPrint at 100 %, stick each tag with its centre at the x, y under it (mm from the point under the "
                     "sheet's centre; x right, y away from you), then measure and correct frame.json.\n";
        return 0;
      };
    }};

}  // namespace
