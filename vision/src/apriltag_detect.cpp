// apriltag_detect.hpp through the AprilTag 3 C library: grey conversion, detector set-up,
// detections copied out and the library's structures freed on every path.
#include "tf/vision/apriltag_detect.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <map>
#include <memory>

#include "tf/sim/error.hpp"

namespace tf::vision {

namespace {

struct DetectorDeleter {
  void operator()(apriltag_detector_t* d) const { apriltag_detector_destroy(d); }
};
struct FamilyDeleter {
  void operator()(apriltag_family_t* f) const { tag36h11_destroy(f); }
};
struct ImageDeleter {
  void operator()(image_u8_t* im) const { image_u8_destroy(im); }
};
struct DetectionsDeleter {
  void operator()(zarray_t* z) const { apriltag_detections_destroy(z); }
};

// What to add to the library's coordinates to put pixel centres on integers. The library
// counts from the top-left pixel's corner: on tags drawn at known positions
// (test_pattern.cpp) its corners sit 0.1 px inside the drawn square on every side with -0.5
// and 0.4 px off in +x and +y with 0.
constexpr double kLibraryOffsetPx = -0.5;

}  // namespace

std::vector<DetectedTag> detect_apriltags(const sim::Image& image, const TagDetectOptions& o) {
  if (image.empty()) throw sim::Error("AprilTag detection: the image is empty");
  std::unique_ptr<image_u8_t, ImageDeleter> grey(image_u8_create(image.width, image.height));
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c) {
      const std::uint8_t* p = &image.rgb[(static_cast<size_t>(r) * image.width + c) * 3];
      grey->buf[r * grey->stride + c] = static_cast<std::uint8_t>((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000);
    }
  std::unique_ptr<apriltag_family_t, FamilyDeleter> family(tag36h11_create());
  std::unique_ptr<apriltag_detector_t, DetectorDeleter> det(apriltag_detector_create());
  apriltag_detector_add_family_bits(det.get(), family.get(), std::max(0, o.max_hamming));
  det->quad_decimate = o.quad_decimate;
  det->quad_sigma = o.quad_sigma;
  det->nthreads = std::max(1, o.threads);
  det->refine_edges = 1;
  std::unique_ptr<zarray_t, DetectionsDeleter> found(apriltag_detector_detect(det.get(), grey.get()));
  std::map<int, DetectedTag> best;
  for (int i = 0; i < zarray_size(found.get()); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found.get(), i, &d);
    if (d->hamming > o.max_hamming || d->decision_margin < o.min_decision_margin) continue;
    DetectedTag t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) t.corners_px[k] = {d->p[k][0] + kLibraryOffsetPx, d->p[k][1] + kLibraryOffsetPx};
    t.center_px = {d->c[0] + kLibraryOffsetPx, d->c[1] + kLibraryOffsetPx};
    auto it = best.find(t.id);
    if (it == best.end() || it->second.decision_margin < t.decision_margin) best[t.id] = t;
  }
  std::vector<DetectedTag> out;
  for (auto& [id, t] : best) out.push_back(t);
  return out;
}

std::array<Eigen::Vector2d, 4> tag_corners_upright(const Eigen::Vector2d& c, double e) {
  const double h = 0.5 * e;
  return {Eigen::Vector2d(c.x() - h, c.y() + h), Eigen::Vector2d(c.x() + h, c.y() + h),
          Eigen::Vector2d(c.x() + h, c.y() - h), Eigen::Vector2d(c.x() - h, c.y() - h)};
}

}  // namespace tf::vision
