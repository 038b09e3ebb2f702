// .flo files (Middlebury) through OpenCV's writer/reader (cv::writeOpticalFlow, from optflow), and the Middlebury colour
// wheel for looking at a field.
#include <cmath>
#include <opencv2/video/tracking.hpp>  // the optflow module's .flo reader and writer, in video since OpenCV 4

#include "optical_flow_cv.hpp"
#include "tf/sim/error.hpp"

namespace tf::vision {

void write_flo(const FlowField& flow, const std::string& path) {
  if (flow.empty()) throw sim::Error(path + ": the flow field is empty, nothing to write");
  if (!cv::writeOpticalFlow(path, detail::to_mat(flow)))
    throw sim::Error(path + ": cannot write the .flo file (check the folder exists and is writable)");
}

FlowField read_flo(const std::string& path) {
  cv::Mat m = cv::readOpticalFlow(path);
  if (m.empty()) throw sim::Error(path + ": not a readable Middlebury .flo file");
  return detail::from_mat(m);
}

namespace {

// The Middlebury wheel: 55 hues, red-yellow-green-cyan-blue-magenta in the counts Baker et
// al. chose so that perceptually similar directions get similar colours.
std::vector<Eigen::Vector3d> colour_wheel() {
  const int RY = 15, YG = 6, GC = 4, CB = 11, BM = 13, MR = 6;
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < RY; ++i) w.emplace_back(255, 255.0 * i / RY, 0);
  for (int i = 0; i < YG; ++i) w.emplace_back(255 - 255.0 * i / YG, 255, 0);
  for (int i = 0; i < GC; ++i) w.emplace_back(0, 255, 255.0 * i / GC);
  for (int i = 0; i < CB; ++i) w.emplace_back(0, 255 - 255.0 * i / CB, 255);
  for (int i = 0; i < BM; ++i) w.emplace_back(255.0 * i / BM, 0, 255);
  for (int i = 0; i < MR; ++i) w.emplace_back(255, 0, 255 - 255.0 * i / MR);
  return w;
}

}  // namespace

sim::Image flow_colour_image(const FlowField& f, double max_mag) {
  static const std::vector<Eigen::Vector3d> wheel = colour_wheel();
  const size_t n = size_t(f.width) * f.height;
  if (!(max_mag > 0)) {
    max_mag = 1e-9;
    for (size_t i = 0; i < n; ++i)
      if (std::isfinite(f.uv[2 * i]) && std::isfinite(f.uv[2 * i + 1])) max_mag = std::max(max_mag, double(std::hypot(f.uv[2 * i], f.uv[2 * i + 1])));
  }
  sim::Image im;
  im.width = f.width;
  im.height = f.height;
  im.rgb.assign(n * 3, 0);
  const int ncols = static_cast<int>(wheel.size());
  for (size_t i = 0; i < n; ++i) {
    const double u = f.uv[2 * i], v = f.uv[2 * i + 1];
    if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > 1e9 || std::abs(v) > 1e9) continue;  // unknown: black
    const double fx = u / max_mag, fy = v / max_mag, rad = std::hypot(fx, fy);
    const double a = std::atan2(-fy, -fx) / M_PI;
    const double fk = (a + 1.0) / 2.0 * (ncols - 1);
    const int k0 = static_cast<int>(std::floor(fk)), k1 = (k0 + 1) % ncols;
    const double t = fk - k0;
    for (int c = 0; c < 3; ++c) {
      double col = ((1 - t) * wheel[k0][c] + t * wheel[k1][c]) / 255.0;
      col = rad <= 1 ? 1 - rad * (1 - col) : col * 0.75;
      im.rgb[3 * i + c] = static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(col, 0.0, 1.0)));
    }
  }
  return im;
}

}  // namespace tf::vision
