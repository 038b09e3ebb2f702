#pragma once
// The calibration pattern of paper §3.3 (figure 5 (a)): Gaussian noise of several resolutions
// in each RGB channel (dense features at many scales for the optical flow), a 24-patch colour
// checker in the layout OpenCV's mcc module detects (MCC24, the X-Rite ColorChecker Classic),
// and one AprilTag (tag36h11) at each corner so that the scan aligns without hand-picked
// corners. The tags and the checker sit in the band just inside the clamp frame, which stays
// flat when the sheet is formed; the mold must stand inside pattern_layout's forming area.
//
// Coordinates: mm on the sheet as it lies after transfer, origin at the sheet centre, x right,
// y away from the operator (as registration_tags.hpp). Pixels: tf::sim::PrintGeometry of the
// sheet at the pattern's dpi, row 0 at y = +length/2. The image is the pattern as it must
// appear on the sheet (mirror it for transfer paper that flips it).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/print/invert.hpp"
#include "tf/vision/registration_tags.hpp"

namespace tf::vision {

struct PatternOptions {
  double sheet_width_mm = 240.0;   // Params::sheet_width_mm
  double sheet_length_mm = 260.0;  // Params::sheet_length_mm
  double clamp_overlap_mm = 10.0;  // Params::clamp_overlap_mm: nothing of the pattern's marks goes under it
  double dpi = 150.0;
  std::uint64_t seed = 1;
  double tag_size_mm = 16.0;       // black square of each corner tag
  double mark_gap_mm = 3.0;        // clamp edge to the marks' white borders, and between marks
  double patch_mm = 9.0;           // checker patch edge
  double patch_gap_mm = 2.5;       // black board between patches and around them
  // Noise feature sizes (mm, one grid cell of Gaussian noise each) per channel R, G, B:
  // different resolutions in each, so that every scale has features in some channel.
  std::array<std::vector<double>, 3> noise_cells_mm{{{0.8, 2.0, 6.0}, {1.1, 3.0, 9.0}, {1.5, 4.5, 14.0}}};
};

struct CheckerPatch {
  int index = 0;                  // 0..23, row by row from the top-left (dark skin) as mcc orders them
  std::string name;
  Eigen::Vector2d center_mm{0, 0};
  Eigen::Vector3d srgb{0, 0, 0};  // printed colour, 0..255 sRGB
};

struct CheckerLayout {
  Eigen::Vector2d center_mm{0, 0};
  double patch_mm = 0, gap_mm = 0;
  double board_width_mm = 0, board_height_mm = 0;  // the black board with its patches
  std::vector<CheckerPatch> patches;               // 24
};

struct PatternLayout {
  double sheet_width_mm = 0, sheet_length_mm = 0, dpi = 0, clamp_overlap_mm = 0;
  std::uint64_t seed = 0;
  sim::PrintGeometry geometry;
  std::vector<RegistrationTag> tags;  // ids 0..3 counter-clockwise from the (-x, -y) corner
  CheckerLayout checker;
  SheetRect forming_area;             // inside the band of marks: where the mold may stand
};

// The 24 patches' names and sRGB values (X-Rite's published sRGB for the ColorChecker Classic).
const std::array<CheckerPatch, 24>& colour_checker_reference();

// Places the marks; throws tf::sim::Error when the sheet is too small for them.
PatternLayout pattern_layout(const PatternOptions& options);

// Renders the pattern (noise, then the checker board, then the tags with their white borders).
sim::Image render_pattern(const PatternLayout& layout, const PatternOptions& options);

// pattern.json: the layout in mm (sheet, dpi, pixels, tags, checker with patch centres and
// colours, forming area). parse_pattern_json reads it back and throws tf::sim::Error naming
// `source` and the field for malformed files.
std::string pattern_json(const PatternLayout& layout);
PatternLayout parse_pattern_json(const std::string& text, const std::string& source);

}  // namespace tf::vision
