#pragma once
// Tags the user prints and fixes to things: the clamp frame's tags (`thermoform frame-template`)
// and the camera calibration board (`thermoform camera-calibrate --board`). Both are tag
// layouts in registration.hpp's one schema; both print at 1:1 (PNG with its DPI, PDF of the
// page's exact size) through sim's print writers.
#include <string>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/vision/registration.hpp"

namespace tf::vision {

// ---- Frame tags: on the clamp frame's top face, around its opening, ids from first_id up
// counter-clockwise from the (-x, -y) corner, in platform coordinates (origin under the sheet's
// centre when the sheet sits where the print expects).
struct FrameTemplateOptions {
  double sheet_width_mm = 240, sheet_length_mm = 260;  // the machine's sheet (Params)
  double clamp_overlap_mm = 10;                        // the frame covers this much of each edge (Params)
  double tag_size_mm = 10;                             // outer black square
  double gap_mm = 3;                                   // opening edge to the tags' white border
  double max_spacing_mm = 60;
  double z_mm = 5;                                     // the frame's top face above the sheet plane
  int first_id = kFirstMachineTagId;
};

// The frame's opening (its inner edge) in platform coordinates.
SheetRect frame_opening(const FrameTemplateOptions& o);
// Throws tf::sim::Error for sizes that leave no opening or ids beyond tag36h11.
TagLayout layout_frame_tags(const FrameTemplateOptions& o);

// ---- Calibration board: a cols x rows grid of tags (ids from first_id), board coordinates
// in mm with the origin at the board's centre.
struct BoardOptions {
  int cols = 6, rows = 8;
  double tag_size_mm = 20, spacing_mm = 26;  // centre to centre
  int first_id = 200;                        // clear of the sheet's and the frame's ids
};
TagLayout layout_calibration_board(const BoardOptions& o);

// ---- Printing at 1:1.
// The tags of `layout` drawn on a page of page_w x page_h mm at their own positions (page
// centre = layout origin), each labelled with its id when `labels` is set.
sim::Image draw_tag_page(const TagLayout& layout, double page_w_mm, double page_h_mm, double dpi, bool labels);
// The frame tags as labels to cut out, on one A4 page in a grid, each captioned with its id,
// its centre and its height ("id 103  x -98.25  y 68.25  z 5.0 mm"). Throws when they do not fit.
sim::Image draw_frame_tag_labels(const TagLayout& frame, double dpi);
// PNG (DPI in the file) and/or PDF of the page (empty paths skipped).
void write_tag_page(const sim::Image& page, double dpi, double page_w_mm, double page_h_mm, const std::string& png_path,
                    const std::string& pdf_path);

inline constexpr double kA4WidthMm = 210, kA4HeightMm = 297;

}  // namespace tf::vision
