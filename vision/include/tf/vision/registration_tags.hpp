#pragma once
// Registration AprilTags on the print (tag36h11): where they go on the sheet, how they are
// drawn into the print image, and registration.json, the record the camera registration
// reads back. Tags sit in a band just inside the clamp frame's inner edge, outside the
// forming area, so that a camera above the clamped sheet sees them and the mold never
// stretches them. Sheet tags use ids 0-99; ids from 100 up belong to the machine frame.
//
// Coordinates: mm on the sheet as it lies after transfer, origin at the sheet centre, x right,
// y away from the operator. size_mm is the edge of the tag's outer black square (tag36h11:
// 8 of its 10 modules; one white module surrounds it and is printed too).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "tf/sim/print/invert.hpp"
#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision {

inline constexpr int kFirstMachineTagId = 100;

struct RegistrationTag {
  int id = 0;
  Eigen::Vector2d center_mm{0, 0};
  double size_mm = 0;
  double z_mm = 0;  // height above the sheet plane: frame tags on the clamp frame's top face; 0 on the sheet
};

struct TagLayoutOptions {
  double size_mm = 10.0;          // outer black square edge
  double clamp_overlap_mm = 10.0; // the clamp frame covers this much of each edge (Params)
  double gap_mm = 2.0;            // between the clamp frame's inner edge and the tags' white border
  double max_spacing_mm = 70.0;   // at most this far between neighbouring tag centres along an edge
};

// Axis-aligned rectangle on the sheet, mm.
struct SheetRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
  bool contains(const Eigen::Vector2d& p) const { return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1; }
};

// The clamp frame's inner edge (what the camera sees of the sheet) and the forming area
// inside the tag band (where the model's print may go).
SheetRect visible_area(double sheet_width_mm, double sheet_length_mm, const TagLayoutOptions& o);
SheetRect forming_area(double sheet_width_mm, double sheet_length_mm, const TagLayoutOptions& o);

// Tags at the four corners of the band and evenly along each edge, ids 0, 1, ... counter-
// clockwise from the (-x, -y) corner. Throws tf::sim::Error when the sheet is too small for
// the band or more than 100 tags would be needed.
std::vector<RegistrationTag> layout_registration_tags(double sheet_width_mm, double sheet_length_mm,
                                                      const TagLayoutOptions& o);

// Draws each tag (with its white border module) into the unmirrored print: pixels whose
// centres fall in a module take its colour. Throws tf::sim::Error for an id outside tag36h11.
void draw_registration_tags(sim::Image& print, const sim::PrintGeometry& g, const std::vector<RegistrationTag>& tags);

// registration.json: {"family": "tag36h11", "tags": [{"id", "center_mm", "size_mm", "z_mm" when not 0}], plus
// "sheet_width_mm", "sheet_length_mm", "mirrored_print"}.
std::string registration_json(const std::vector<RegistrationTag>& tags, double sheet_width_mm,
                              double sheet_length_mm, bool mirrored_print);
// Reads it back; throws tf::sim::Error naming `source` and the field for malformed files.
std::vector<RegistrationTag> parse_registration_json(const std::string& text, const std::string& source);

}  // namespace tf::vision
