#pragma once
// The print as the user takes it to the printer: the inverted model texture (sim/invert.hpp)
// on the full sheet, clamp-line and crop marks, the registration tags between the forming
// area and the clamp frame, then written as print.png (with its DPI), print.pdf (1:1) and
// registration.json. Shared by `thermoform invert` and `thermoform prepare`.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "tf/sim/print/invert.hpp"
#include "tf/sim/params.hpp"
#include "tf/vision/registration_tags.hpp"

namespace tf::host {

struct PrintLayoutOptions {
  double dpi = 300;
  // Mirror left-right for transfer papers printed face down. Default off: the PNG then shows
  // the sheet as seen from above after transfer (docs/print-image.md).
  bool mirror = false;
  Eigen::Vector3d background_rgb{1, 1, 1};
  bool marks = true;   // clamp line and crop marks
  bool tags = true;    // registration tags
  double tag_size_mm = 10.0;
  double max_gap_mm = 2.0;  // sheet-to-model distance that still counts as contact (invert.hpp)
};

struct LaidOutPrint {
  sim::PrintImage print;                        // unmirrored, marks and tags drawn
  std::vector<vision::RegistrationTag> tags;
  vision::SheetRect forming_area;               // where the model's print may go
  std::vector<std::string> warnings;            // inversion's and the layout's
};

// Tag layout options for a sheet: the clamp overlap comes from the machine parameters.
vision::TagLayoutOptions tag_options(const sim::Params& params, const PrintLayoutOptions& o);

// Parses "#RRGGBB" or "R,G,B" (0-255) into [0,1]^3; throws tf::sim::Error naming the flag.
Eigen::Vector3d parse_colour(const std::string& text, const std::string& flag);

LaidOutPrint lay_out_print(const sim::SheetCorrespondence& sheet, const sim::Mesh& model, const sim::Params& params,
                           const PrintLayoutOptions& options, const sim::ProgressFn& progress = {});

// Writes the files that are named (empty paths are skipped); the PNG and PDF are mirrored when
// options.mirror is set, registration.json always gives the tags as they sit on the sheet.
void write_print_files(const LaidOutPrint& print, const sim::Params& params, const PrintLayoutOptions& options,
                       const std::string& png_path, const std::string& pdf_path, const std::string& registration_path);

}  // namespace tf::host
