#pragma once
// Shared by the flow, colour and measure tests: the pattern at a given size, smooth warps
// with exact ground truth, and a scan's degradations (blur, noise, lighting, colour cast).
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/optical_flow.hpp"

namespace tf::vision::test_images {

// A 260 mm square sheet's pattern at n x n pixels (200 dpi at n = 2048).
inline PatternOptions square_pattern_options(int n, std::uint64_t seed = 7) {
  PatternOptions o;
  o.sheet_width_mm = o.sheet_length_mm = 260.0;
  o.dpi = n * 25.4 / o.sheet_width_mm;
  o.seed = seed;
  return o;
}

inline cv::Mat rgb_mat(const sim::Image& im) {
  return cv::Mat(im.height, im.width, CV_8UC3, const_cast<std::uint8_t*>(im.rgb.data())).clone();
}
inline sim::Image image_of(const cv::Mat& rgb) {
  sim::Image im;
  im.width = rgb.cols;
  im.height = rgb.rows;
  im.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return im;
}

// A smooth field: a rotation by `rotation_rad` about the centre plus a translation plus
// `modes` random sinusoids of amplitude up to `amplitude_px` and wavelengths 0.3-1 of the
// image. Not a homography for modes > 0.
struct SmoothWarp {
  double rotation_rad = 0, tx = 0, ty = 0;
  struct Mode { double ax, ay, kx, ky, phase; };
  std::vector<Mode> modes;
  double cx = 0, cy = 0;

  static SmoothWarp random(int w, int h, double amplitude_px, int modes, double rotation_rad, double tx, double ty, unsigned seed) {
    SmoothWarp s;
    s.rotation_rad = rotation_rad, s.tx = tx, s.ty = ty, s.cx = 0.5 * (w - 1), s.cy = 0.5 * (h - 1);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < modes; ++i) {
      const double lam = (0.3 + 0.7 * u(rng)) * std::max(w, h), ang = 2 * M_PI * u(rng);
      s.modes.push_back({amplitude_px * (2 * u(rng) - 1) / std::sqrt(double(modes)), amplitude_px * (2 * u(rng) - 1) / std::sqrt(double(modes)),
                         2 * M_PI / lam * std::cos(ang), 2 * M_PI / lam * std::sin(ang), 2 * M_PI * u(rng)});
    }
    return s;
  }
  // Scales the waves so that the largest displacement over a w x h image is max_px (the
  // rotation and translation stay).
  SmoothWarp& waves_up_to(double max_px, int w, int h) {
    double m = 0;
    SmoothWarp waves = *this;
    waves.rotation_rad = waves.tx = waves.ty = 0;
    for (int y = 0; y < h; y += 16)
      for (int x = 0; x < w; x += 16) m = std::max(m, cv::norm(waves.at(x, y)));
    for (Mode& md : modes) md.ax *= max_px / m, md.ay *= max_px / m;
    return *this;
  }
  cv::Vec2d at(double x, double y) const {
    const double c = std::cos(rotation_rad), sn = std::sin(rotation_rad), dx = x - cx, dy = y - cy;
    double u = c * dx - sn * dy - dx + tx, v = sn * dx + c * dy - dy + ty;
    for (const Mode& m : modes) {
      const double s = std::sin(m.kx * x + m.ky * y + m.phase);
      u += m.ax * s;
      v += m.ay * s;
    }
    return {u, v};
  }
};

// flow truth on the reference's pixels and the warped image img with img(x + f(x)) = ref(x):
// img(y) = ref(x) where x + f(x) = y, x found by fixed-point iteration (the warps are
// contractive: their gradients stay well below one).
inline void warp_by(const cv::Mat& ref, const SmoothWarp& w, cv::Mat& img, FlowField& truth) {
  truth.width = ref.cols;
  truth.height = ref.rows;
  truth.uv.resize(size_t(ref.cols) * ref.rows * 2);
  cv::Mat map(ref.size(), CV_32FC2);
  for (int y = 0; y < ref.rows; ++y)
    for (int x = 0; x < ref.cols; ++x) {
      const cv::Vec2d f = w.at(x, y);
      truth.uv[(size_t(y) * ref.cols + x) * 2] = float(f[0]);
      truth.uv[(size_t(y) * ref.cols + x) * 2 + 1] = float(f[1]);
      double px = x, py = y;
      for (int it = 0; it < 14; ++it) {
        const cv::Vec2d g = w.at(px, py);
        px = x - g[0];
        py = y - g[1];
      }
      map.at<cv::Vec2f>(y, x) = cv::Vec2f(float(px), float(py));
    }
  cv::remap(ref, img, map, cv::noArray(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
}

// A scan's degradations on an RGB image: colour cast (per-channel gain and offset), a lighting
// gradient across the image, Gaussian blur and sensor noise.
inline cv::Mat degrade(const cv::Mat& rgb, double blur_sigma, double noise_sd, unsigned seed) {
  cv::Mat f;
  rgb.convertTo(f, CV_32FC3);
  const cv::Vec3f gain(1.12f, 0.93f, 0.78f), offset(6.f, -4.f, 10.f);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x) {
      const float light = 0.7f + 0.45f * float(x) / f.cols + 0.15f * float(y) / f.rows;
      cv::Vec3f& p = f.at<cv::Vec3f>(y, x);
      for (int k = 0; k < 3; ++k) p[k] = (p[k] * gain[k] + offset[k]) * light;
    }
  if (blur_sigma > 0) cv::GaussianBlur(f, f, cv::Size(), blur_sigma);
  cv::Mat noise(f.size(), CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, noise_sd);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}

// Pixels whose flow target lies at least `margin` inside the image.
inline std::vector<std::uint8_t> inside_mask(const FlowField& truth, double margin) {
  std::vector<std::uint8_t> m(size_t(truth.width) * truth.height, 0);
  for (int y = 0; y < truth.height; ++y)
    for (int x = 0; x < truth.width; ++x) {
      const double tx = x + truth.u(x, y), ty = y + truth.v(x, y);
      m[size_t(y) * truth.width + x] = tx >= margin && ty >= margin && tx < truth.width - margin && ty < truth.height - margin &&
                                       x >= margin && y >= margin && x < truth.width - margin && y < truth.height - margin;
    }
  return m;
}

}  // namespace tf::vision::test_images

namespace tf::vision::test_images {

// Clears from `mask` the pattern's marks (the tags with their white border, the checker with
// its white margin): uniform areas that carry no motion information.
inline void exclude_marks(std::vector<std::uint8_t>& mask, const PatternLayout& L, int width) {
  auto clear = [&](Eigen::Vector2d lo, Eigen::Vector2d hi) {
    const Eigen::Vector2d a = L.geometry.pixel_of_mm({lo.x(), hi.y()}), b = L.geometry.pixel_of_mm({hi.x(), lo.y()});
    for (int y = std::max(0, int(a.y()) - 2); y < std::min(L.geometry.height_px, int(b.y()) + 3); ++y)
      for (int x = std::max(0, int(a.x()) - 2); x < std::min(width, int(b.x()) + 3); ++x) mask[size_t(y) * width + x] = 0;
  };
  for (const auto& t : L.tags) {
    const double h = 0.5 * t.size_mm * 10.0 / 8.0;
    clear(t.center_mm - Eigen::Vector2d(h, h), t.center_mm + Eigen::Vector2d(h, h));
  }
  const auto& c = L.checker;
  const Eigen::Vector2d h(0.5 * c.board_width_mm + 3.0, 0.5 * c.board_height_mm + 3.0);
  clear(c.center_mm - h, c.center_mm + h);
}

}  // namespace tf::vision::test_images
