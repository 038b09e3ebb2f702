// registration.hpp TagDetector: libapriltag finds the tags (quads on a decimated image, edges
// refined by the library at full resolution), then each corner is refined once more by fitting
// straight lines to the tag's four outer edges at full resolution and intersecting them.
//
// Why the second step: AprilTag's own refinement places each edge where the gradient is
// steepest along a few coarse samples; the sheet offset wants the corners to a few hundredths
// of a pixel. Along every edge, dozens of cross-sections are sampled (bilinear, quarter-pixel
// steps) and the point where the intensity crosses the midpoint between the local dark and
// light levels is taken: with a symmetric blur that is the edge, and using local levels makes
// it indifferent to uneven lighting. A total-least-squares line through those points averages
// the pixel noise down; adjacent lines meet at the corner.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "grey_image.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"

namespace tf::vision {

struct TagDetector::Impl {
  DetectionOptions options;
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
};

TagDetector::TagDetector(const DetectionOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->family = tag36h11_create();
  impl_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(impl_->detector, impl_->family, std::clamp(options.max_hamming, 0, 2));
  impl_->detector->quad_decimate = static_cast<float>(std::max(1.0, options.quad_decimate));
  impl_->detector->quad_sigma = static_cast<float>(options.quad_sigma);
  impl_->detector->refine_edges = options.refine_edges;
  impl_->detector->nthreads = std::max(1, options.threads);
}

TagDetector::~TagDetector() {
  apriltag_detector_destroy(impl_->detector);
  tag36h11_destroy(impl_->family);
}

namespace {

struct GreyView {
  const std::uint8_t* p;
  int w, h, stride;
  // Bilinear at (x, y), pixel centres at integers; false outside the image.
  bool sample(double x, double y, double& v) const {
    if (!(x >= 0 && y >= 0 && x <= w - 1.001 && y <= h - 1.001)) return false;
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const double fx = x - x0, fy = y - y0;
    const std::uint8_t* r0 = p + static_cast<size_t>(y0) * stride + x0;
    const std::uint8_t* r1 = r0 + stride;
    v = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
    return true;
  }
};

// A line n.x = c with |n| = 1.
struct Line {
  Eigen::Vector2d n;
  double c;
};

// Edge points along the edge a -> b of a dark square (`inside` is a point inside it): for each
// cross-section, where the profile crosses halfway between its dark and light ends. Returns
// false when too few cross-sections are usable (edge out of the image or washed out).
bool fit_edge(const GreyView& im, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& inside,
              double half_width, Line& out) {
  const Eigen::Vector2d t = (b - a).normalized();
  Eigen::Vector2d n(-t.y(), t.x());
  if (n.dot(inside - a) > 0) n = -n;  // n points outwards, to the light side
  const double len = (b - a).norm();
  const double margin = half_width + 1.5;
  if (len < 2 * margin + 4) return false;
  const int sections = std::clamp(static_cast<int>((len - 2 * margin) / 1.0), 4, 200);
  const double step = 0.25;
  const int ns = static_cast<int>(std::round(2 * half_width / step)) + 1;
  std::vector<double> prof(ns);
  std::vector<Eigen::Vector2d> pts;
  pts.reserve(sections);
  for (int k = 0; k < sections; ++k) {
    const double s = margin + (len - 2 * margin) * (k + 0.5) / sections;
    const Eigen::Vector2d base = a + s * t;
    bool ok = true;
    for (int i = 0; i < ns && ok; ++i) {
      const Eigen::Vector2d q = base + (-half_width + i * step) * n;
      ok = im.sample(q.x(), q.y(), prof[i]);
    }
    if (!ok) continue;
    const int tail = std::max(2, ns / 6);
    double dark = 0, light = 0;
    for (int i = 0; i < tail; ++i) dark += prof[i], light += prof[ns - 1 - i];
    dark /= tail;
    light /= tail;
    if (light - dark < 15) continue;  // no usable contrast here
    const double mid = 0.5 * (dark + light);
    // The crossing nearest the nominal edge (the profile's middle).
    double best = 1e9, where = 0;
    for (int i = 0; i + 1 < ns; ++i) {
      if ((prof[i] - mid) * (prof[i + 1] - mid) > 0 || prof[i] == prof[i + 1]) continue;
      const double f = (mid - prof[i]) / (prof[i + 1] - prof[i]);
      const double o = -half_width + (i + f) * step;
      if (std::abs(o) < std::abs(best)) best = o, where = o;
    }
    if (best > 1e8) continue;
    pts.push_back(base + where * n);
  }
  if (static_cast<int>(pts.size()) < std::max(4, sections / 2)) return false;
  // Total least squares, then once more without the points beyond 3 sigma (specks, texture).
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : pts) mean += p;
    mean /= static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    out.n = es.eigenvectors().col(0);
    out.c = out.n.dot(mean);
    if (pass == 1) break;
    double ss = 0;
    for (const auto& p : pts) ss += std::pow(out.n.dot(p) - out.c, 2);
    const double sigma = std::sqrt(ss / pts.size());
    std::vector<Eigen::Vector2d> kept;
    for (const auto& p : pts)
      if (std::abs(out.n.dot(p) - out.c) <= 3 * sigma + 1e-9) kept.push_back(p);
    if (kept.size() < 4) break;
    pts.swap(kept);
  }
  return true;
}

bool intersect(const Line& l1, const Line& l2, Eigen::Vector2d& p) {
  Eigen::Matrix2d A;
  A << l1.n.transpose(), l2.n.transpose();
  if (std::abs(A.determinant()) < 1e-6) return false;
  p = A.inverse() * Eigen::Vector2d(l1.c, l2.c);
  return true;
}

// Refines the four corners in place; leaves them as they were when any edge cannot be fitted.
void refine_corners(const GreyView& im, DetectedTag& tag) {
  const Eigen::Vector2d* c = tag.corners_px.data();
  const double edge = 0.25 * ((c[1] - c[0]).norm() + (c[2] - c[1]).norm() + (c[3] - c[2]).norm() + (c[0] - c[3]).norm());
  const double module = edge / 8.0;  // tag36h11: the black square is 8 modules
  const double half_width = std::clamp(0.45 * module, 1.0, 4.0);
  const Eigen::Vector2d centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  Line lines[4];
  for (int i = 0; i < 4; ++i)
    if (!fit_edge(im, c[i], c[(i + 1) % 4], centre, half_width, lines[i])) return;
  Eigen::Vector2d refined[4];
  for (int i = 0; i < 4; ++i) {
    if (!intersect(lines[(i + 3) % 4], lines[i], refined[i])) return;
    if ((refined[i] - c[i]).norm() > std::max(2.0, module)) return;  // a fit gone astray: keep AprilTag's
  }
  for (int i = 0; i < 4; ++i) tag.corners_px[i] = refined[i];
  tag.center_px = 0.25 * (refined[0] + refined[1] + refined[2] + refined[3]);
}

}  // namespace

std::vector<DetectedTag> TagDetector::detect(const std::uint8_t* grey, int width, int height, int stride) const {
  if (!grey || width <= 0 || height <= 0 || stride < width) throw sim::Error("tag detection: empty image");
  image_u8_t im{width, height, stride, const_cast<std::uint8_t*>(grey)};
  zarray_t* dets = apriltag_detector_detect(impl_->detector, &im);
  std::vector<DetectedTag> out;
  const GreyView view{grey, width, height, stride};
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d;
    zarray_get(dets, i, &d);
    if (d->hamming > impl_->options.max_hamming || d->decision_margin < impl_->options.min_decision_margin) continue;
    DetectedTag t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) t.corners_px[k] = Eigen::Vector2d(d->p[k][0], d->p[k][1]);
    t.center_px = Eigen::Vector2d(d->c[0], d->c[1]);
    if (impl_->options.subpixel) refine_corners(view, t);
    out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  // The same id twice (a tag printed twice, a reflection): keep the better decode only.
  std::sort(out.begin(), out.end(), [](const DetectedTag& a, const DetectedTag& b) {
    return a.id != b.id ? a.id < b.id : a.decision_margin > b.decision_margin;
  });
  out.erase(std::unique(out.begin(), out.end(), [](const DetectedTag& a, const DetectedTag& b) { return a.id == b.id; }),
            out.end());
  return out;
}

std::vector<DetectedTag> TagDetector::detect(const sim::Image& rgb) const {
  if (rgb.empty() || rgb.rgb.size() < static_cast<size_t>(rgb.width) * rgb.height * 3)
    throw sim::Error("tag detection: empty image " + rgb.source_path);
  const auto grey = grey_of(rgb);
  return detect(grey.data(), rgb.width, rgb.height, rgb.width);
}

}  // namespace tf::vision
