#include "cv_image.hpp"

#include <opencv2/imgproc.hpp>

#include "tf/sim/error.hpp"

namespace tf::vision::detail {

cv::Mat to_bgr(const sim::Image& image) {
  if (image.empty() || image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
    throw sim::Error("image" + (image.source_path.empty() ? std::string() : " " + image.source_path) +
                     ": empty or its pixel buffer does not match its size");
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

sim::Image from_bgr(const cv::Mat& m) {
  cv::Mat rgb;
  if (m.type() == CV_8UC1)
    cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB);
  else if (m.type() == CV_8UC3)
    cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  else
    throw sim::Error("internal: from_bgr needs an 8-bit grey or BGR image");
  sim::Image out;
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  if (!rgb.isContinuous()) {
    out.rgb.clear();
    for (int r = 0; r < rgb.rows; ++r) out.rgb.insert(out.rgb.end(), rgb.ptr(r), rgb.ptr(r) + rgb.cols * 3);
  }
  return out;
}

}  // namespace tf::vision::detail
