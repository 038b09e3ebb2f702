#pragma once
// The measured deformation of a formed calibration sheet (paper §3.3): a textured scan of the
// formed part is flattened (ARAP), its texture rendered in the flat domain, the pattern
// aligned to it by a homography from the detected corner AprilTags, the texture colour-
// corrected with the detected checker, the dense flow from the aligned pattern to the texture
// computed, and every point of a grid on the flat sheet followed through the homography, the
// flow and the flattening back to its 3D position on the scan.
//
// Frames: flat_mm as in calibration_pattern.hpp (sheet centre at the origin). With a mold,
// positions are in the MOLD file's coordinates (as FORMED.obj): the tags lie in the clamp
// plane, at z = mold's lowest z - mold_final_height_mm, the sheet centre over the centre of the
// mold's x-y bounding box (docs/simulation.md), and a similarity (Umeyama, with scale: a
// photogrammetry scan has no reliable unit) maps the scan's tag corners there. Without a mold
// the scan's own coordinates (taken as mm) are kept.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/progress.hpp"
#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/flatten.hpp"
#include "tf/vision/optical_flow.hpp"

namespace tf::vision {

struct MeasureOptions {
  double grid_mm = 2.0;               // spacing of the measured points on the flat sheet
  double mold_final_height_mm = 0.0;  // Params::mold_final_height_mm, with a mold
  FlowOptions flow;
  FlattenOptions flatten;
  int min_tags = 3;                   // of the pattern's corner tags, for the homography
};

struct MeasuredPoint {
  Eigen::Vector2d flat_mm{0, 0};
  Eigen::Vector3d position_mm{0, 0, 0};
  double confidence = 0;  // local normalised cross-correlation of pattern and scan after the flow, in [0, 1]
};

struct MeasureResult {
  std::vector<MeasuredPoint> points;
  std::vector<std::string> warnings;  // e.g. the checker was not found and colours stay uncorrected
  std::string frame;                  // "mold" or "scan"
  // Diagnostics and the pictures of figure 5 (d)-(f).
  sim::Image scan_flat;               // (d) the scan's texture in its flat domain, colour-corrected when the checker was found
  sim::Image pattern_aligned;         // (e) the pattern warped onto it by the tag homography
  sim::Image flow_picture;            // (f) the flow, Middlebury colours, black off the scan
  FlowField flow;
  FlowReport flow_report;
  FlattenResult flattening;           // (its `flat` is in the scan's units)
  SurfaceTopology topology;
  std::vector<int> tags_found, tags_missing;
  bool mirrored = false;              // the flat domain had to be mirrored for the tags to read
  double homography_rms_px = 0;       // tag corners after the homography
  double frame_rms_mm = 0;            // tag corners after the similarity to the mold frame
  double frame_scale = 1;             // scan units to mm
  bool colour_corrected = false;
  double checker_delta_e_before = 0, checker_delta_e_after = 0;  // mean CIE76 over the 24 patches
  double seconds = 0;
};

struct MoldFrame {
  Eigen::Vector2d sheet_centre_mm{0, 0};  // mold file coordinates of the sheet centre (x, y)
  double clamp_plane_z_mm = 0;
};
// From the mold's bounds and Params::mold_final_height_mm (see the header comment).
MoldFrame mold_frame(const sim::Mesh& mold, double mold_final_height_mm);

// `scan` as tf::sim::load_model gives it (metres), textured. Throws tf::sim::Error for a scan
// without texture or not a disk, for too few tags (naming the missing ids) and for a flow that
// fails; a checker that is not found is a warning.
MeasureResult measure_scan(const sim::Mesh& scan, const sim::Image& pattern, const PatternLayout& layout,
                           const std::optional<MoldFrame>& mold, const MeasureOptions& options = {},
                           const sim::ProgressFn& progress = {});

// MEASURED.json: {"mold": FILE or null, "frame", "points": [{"flat_mm", "position_mm",
// "confidence"}], plus the diagnostics above}.
std::string measured_json(const MeasureResult& result, const std::string& mold_file, const std::string& scan_file,
                          const std::string& pattern_file);

}  // namespace tf::vision
