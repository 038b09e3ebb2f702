#pragma once
// Camera registration of the printed sheet against the machine (issue 13): where the print
// sits relative to where the mold expects it, from one camera image of the clamped sheet.
//
// Coordinates (docs/registration.md): the platform plane, mm, x to the operator's right, y away
// from the operator, z up; the origin is the point of the platform under the sheet's centre
// when the sheet sits exactly where the print expects. The sheet plane is z = 0; frame tags
// sit on the clamp frame's top face at their z_mm above it.
//
// The estimate: every tag is detected (libapriltag, edge refinement), its corners refined to
// subpixel; the camera's pose relative to the platform comes from the frame tags' corners at
// their surveyed 3D positions (x, y, z_mm); the sheet tags' corner rays are intersected with
// the sheet plane z = 0 and a rigid motion fitted to them. The result is reported as
//     platform point = R(rotation_deg) * sheet point + (dx_mm, dy_mm),
// rotation counter-clockwise seen from above, about the sheet's centre.
//
// OpenCV stays out of this header; images cross it as tf::sim::Image (8-bit RGB).
#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/vision/registration_tags.hpp"

namespace tf::vision {

// ---------------------------------------------------------------------------------------------
// Layout files: one schema for the sheet's registration.json (as prepare writes it) and the
// frame's frame.json:
//   {"family": "tag36h11", "tags": [{"id": N, "center_mm": [x, y], "size_mm": S, "z_mm": Z}]}
// S the edge of the outer black square, z_mm the tag's height above the sheet plane (0 when
// absent). Other fields (sheet_width_mm, ...) are kept but not needed.
struct TagLayout {
  std::string family = "tag36h11";
  std::vector<RegistrationTag> tags;  // RegistrationTag::z_mm is the height above the sheet plane
  std::string source;                 // the file it came from, for messages
  const RegistrationTag* find(int id) const;
};

// Parse/load; throw tf::sim::Error naming the file and the item (duplicate ids, a family other
// than tag36h11, a size <= 0, a missing field).
TagLayout parse_tag_layout(const std::string& text, const std::string& source);
TagLayout load_tag_layout(const std::string& path);
std::string tag_layout_json(const TagLayout& layout);

// ---------------------------------------------------------------------------------------------
// camera.json: {"camera_matrix": [9 numbers, row-major], "distortion_coefficients":
// [k1, k2, p1, p2, k3] (OpenCV's order), "image_size": [width, height]}, plus what
// camera-calibrate records (reprojection_error_px, views, board).
struct CameraModel {
  Eigen::Matrix3d camera_matrix = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 5, 1> distortion = Eigen::Matrix<double, 5, 1>::Zero();
  int width = 0, height = 0;
  double reprojection_error_px = -1;  // from calibration; -1 when unknown
  int views = 0;                      // calibration images used; 0 when unknown
  std::string source;
};

CameraModel parse_camera(const std::string& text, const std::string& source);
CameraModel load_camera(const std::string& path);
std::string camera_json(const CameraModel& camera);

// Throws tf::sim::Error when an image of width x height cannot have been taken with this
// calibration ("camera.json is for 1280 x 720, the image is 1920 x 1080: calibrate ...").
void check_image_size(const CameraModel& camera, int width, int height, const std::string& image_name);

// Loads PNG/JPEG/... through OpenCV as 8-bit RGB; throws tf::sim::Error naming the path.
sim::Image load_camera_image(const std::string& path);
// Writes an 8-bit RGB image (PNG, or what the extension names); throws naming the path.
void save_camera_image(const sim::Image& rgb, const std::string& path);

// ---------------------------------------------------------------------------------------------
// Detection (shared by registration and camera calibration).
// One type for every part of vision/ that finds tags (registration, camera calibration, the
// calibration scan's pattern).
struct DetectedTag {
  int id = 0;
  // Corners of the outer black square in image pixels (x right, y down, pixel centres at
  // integers), refined to subpixel, in the tag's own order: the tag's (-x,-y), (+x,-y), (+x,+y),
  // (-x,+y) corners in its coordinates with y up, i.e. bottom-left, bottom-right, top-right,
  // top-left of the upright tag.
  std::array<Eigen::Vector2d, 4> corners_px;
  Eigen::Vector2d center_px{0, 0};
  double decision_margin = 0;
  int hamming = 0;
};

struct DetectionOptions {
  double quad_decimate = 2.0;   // AprilTag's quad search on a decimated image (speed); corners are refined at full resolution
  double quad_sigma = 0.0;
  bool refine_edges = true;
  int threads = 2;
  int max_hamming = 1;          // detections with more corrected bits are discarded
  double min_decision_margin = 20;
  bool subpixel = true;         // refine corners by fitting the tag's four edges at full resolution
};

// Tag36h11 detections in an 8-bit grey image (row-major, `stride` bytes per row). Keeps its
// AprilTag detector between calls; not thread-safe (one per thread).
class TagDetector {
 public:
  explicit TagDetector(const DetectionOptions& options = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;
  std::vector<DetectedTag> detect(const std::uint8_t* grey, int width, int height, int stride) const;
  std::vector<DetectedTag> detect(const sim::Image& rgb) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------------------
// Registration.
struct RegistrationOptions {
  DetectionOptions detection;
  int min_frame_tags = 2;              // frame tags needed for the camera's pose (each gives 4 corners)
  int min_sheet_tags = 3;              // sheet tags needed for the rigid fit
  double max_tag_residual_mm = 0.5;    // a sheet tag further than this from the fit is dropped (and named)
  double max_frame_reprojection_px = 2.0;  // frame pose worse than this is an error
  double max_offset_mm = 50;           // larger offsets mean the wrong sheet or layout: error
  bool use_tag_heights = true;         // false ignores z_mm (for showing what that costs)
  bool try_mirrored = true;            // when few sheet tags are found, look for mirror-image tags
};

enum class SheetPlacement {
  normal,         // print side up, the way prepare laid it out
  turned_around,  // rotated by about 180 degrees (far edge at the operator)
  mirrored,       // tags read mirror-image: sheet face down (transparent sheet) or the print mirrored wrongly
  not_found,      // too few sheet tags to say
};
const char* to_string(SheetPlacement p);

struct TagResidual {
  int id = 0;
  bool frame = false;             // a frame tag (residual: reprojection, px) or a sheet tag (mm on the platform)
  Eigen::Vector2d expected{0, 0}; // sheet tag: R p + d (mm); frame tag: projected centre (px)
  Eigen::Vector2d measured{0, 0}; // sheet tag: measured centre on the sheet plane (mm); frame tag: detected centre (px)
  double residual = 0;            // rms over the tag's 4 corners: mm (sheet) or px (frame)
  bool used = true;               // false: dropped as an outlier (see warnings)
};

struct RegistrationResult {
  bool ok = false;                // an offset was measured (false: see error)
  std::string error;              // why not, in words (too few tags, mirrored sheet, ...)

  // platform point = R(rotation_deg) p + (dx_mm, dy_mm) for sheet point p (mm).
  double dx_mm = 0, dy_mm = 0, rotation_deg = 0;
  // One-sigma uncertainty from the fit's residuals and the frame pose's covariance.
  double sigma_dx_mm = 0, sigma_dy_mm = 0, sigma_rotation_deg = 0;
  // Largest displacement |R p + d - p| over the sheet's tag positions (which surround the
  // forming area): the number a tolerance is checked against.
  double max_displacement_mm = 0;
  double rms_sheet_residual_mm = 0;   // over the sheet tags used
  double frame_reprojection_px = 0;   // rms over the frame tags' corners

  std::vector<int> frame_tags_used, sheet_tags_used;
  std::vector<int> frame_tags_missing, sheet_tags_missing;  // in the layouts, not found (occluded, out of view)
  std::vector<int> unknown_tags;                            // detected but in neither layout
  std::vector<TagResidual> residuals;
  std::vector<std::string> warnings;                        // missing/occluded tags, outliers, ...
  SheetPlacement placement = SheetPlacement::not_found;

  // The camera's pose: x_camera = R_camera * x_platform + t_camera (mm), for drawing.
  Eigen::Matrix3d R_camera = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_camera = Eigen::Vector3d::Zero();
  bool pose_ok = false;

  std::vector<DetectedTag> detections;
  double detect_ms = 0, estimate_ms = 0;

  // "move the sheet 1.2 mm left and 0.4 mm towards you, turn it 0.10 deg clockwise", or
  // "the sheet sits within 0.05 mm" when nothing needs doing.
  std::string correction_text() const;
};

// Holds the camera, the layouts and an AprilTag detector; register_image may be called per
// frame (the daemon's live view). Throws tf::sim::Error at construction for layouts that
// cannot work (fewer than min tags, ids overlapping between frame and sheet).
class SheetRegistrar {
 public:
  SheetRegistrar(CameraModel camera, TagLayout frame, TagLayout sheet, RegistrationOptions options = {});
  ~SheetRegistrar();
  // Throws tf::sim::Error when the image size does not match the camera; everything else
  // (too few tags, mirrored sheet) comes back in the result with ok = false and error set.
  RegistrationResult register_image(const sim::Image& rgb) const;
  const CameraModel& camera() const;
  const TagLayout& frame() const;
  const TagLayout& sheet() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The estimate alone, from tags already detected (corners in distorted image pixels): what
// register_image does after detection. For tests and for detections made elsewhere.
RegistrationResult estimate_offset(const std::vector<DetectedTag>& detections, const CameraModel& camera,
                                   const TagLayout& frame, const TagLayout& sheet, const RegistrationOptions& options = {});

// The four corners of a tag's outer black square in its layout's mm, in DetectedTag's order.
std::array<Eigen::Vector2d, 4> tag_corners_mm(const RegistrationTag& tag);

// One-shot form of SheetRegistrar.
RegistrationResult register_sheet(const sim::Image& rgb, const CameraModel& camera, const TagLayout& frame,
                                  const TagLayout& sheet, const RegistrationOptions& options = {});

// offset.json: {"ok", "error", "dx_mm", "dy_mm", "rotation_deg", "uncertainty": {"dx_mm", ...},
// "max_displacement_mm", "placement", "correction", "frame_tags_used", "sheet_tags_used",
// "frame_tags_missing", "sheet_tags_missing", "residuals": [...], "warnings", "convention"}.
std::string offset_json(const RegistrationResult& result);

// The camera image with the detected tags outlined (frame tags blue, sheet tags green, dropped
// ones red), where the sheet tags should be (zero offset) drawn as yellow crosses joined to
// where they are, and the correction in words across the top. Needs a result with pose_ok
// for the expected positions; otherwise draws what was detected and the error.
sim::Image draw_registration_overlay(const sim::Image& rgb, const CameraModel& camera, const TagLayout& sheet,
                                     const RegistrationResult& result);

}  // namespace tf::vision
