// colour_correction.hpp through opencv_mcc: CCheckerDetector for the chart, ccm for the fit.
#include "tf/vision/colour_correction.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <opencv2/mcc.hpp>
#include <opencv2/mcc/ccm.hpp>

#include "cv_image.hpp"
#include "tf/sim/error.hpp"

namespace tf::vision {

struct ColourCorrection::Model {
  mutable cv::ccm::ColorCorrectionModel ccm;  // infer() is not const in OpenCV 4.6
  explicit Model(cv::ccm::ColorCorrectionModel m) : ccm(std::move(m)) {}
};

namespace {

cv::Mat colours_mat(const CheckerColours& c) {
  cv::Mat m(24, 1, CV_64FC3);
  for (int i = 0; i < 24; ++i) m.at<cv::Vec3d>(i) = cv::Vec3d(c[i].x() / 255.0, c[i].y() / 255.0, c[i].z() / 255.0);
  return m;
}

}  // namespace

std::optional<CheckerReading> detect_colour_checker(const sim::Image& image, const PixelRect& where) {
  const cv::Mat bgr = detail::to_bgr(image);
  cv::Ptr<cv::mcc::CCheckerDetector> detector = cv::mcc::CCheckerDetector::create();
  bool found = false;
  if (where.empty()) {
    found = detector->process(bgr, cv::mcc::MCC24, 1);
  } else {
    const cv::Rect r = cv::Rect(where.x0, where.y0, where.x1 - where.x0, where.y1 - where.y0) & cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (r.area() <= 0) return std::nullopt;
    found = detector->process(bgr, cv::mcc::MCC24, std::vector<cv::Rect>{r}, 1);
  }
  if (!found) return std::nullopt;
  cv::Ptr<cv::mcc::CChecker> checker = detector->getBestColorChecker();
  if (!checker) return std::nullopt;
  const cv::Mat charts = checker->getChartsRGB();  // 72 rows (patch, channel), column 1 the mean
  if (charts.rows != 72) return std::nullopt;
  CheckerReading out;
  for (int i = 0; i < 24; ++i)
    out.srgb[i] = {charts.at<double>(3 * i, 1), charts.at<double>(3 * i + 1, 1), charts.at<double>(3 * i + 2, 1)};
  const std::vector<cv::Point2f> box = checker->getBox();
  for (int k = 0; k < 4 && k < static_cast<int>(box.size()); ++k) out.box_px[k] = {box[k].x, box[k].y};
  return out;
}

ColourCorrection::ColourCorrection(const CheckerColours& seen, const CheckerColours& printed) {
  try {
    cv::ccm::ColorCorrectionModel m(colours_mat(seen), colours_mat(printed), cv::ccm::COLOR_SPACE_sRGB);
    m.setColorSpace(cv::ccm::COLOR_SPACE_sRGB);
    m.setCCM_TYPE(cv::ccm::CCM_3x3);
    m.setDistance(cv::ccm::DISTANCE_CIE2000);
    m.setLinear(cv::ccm::LINEARIZATION_GAMMA);
    m.setLinearGamma(2.2);
    m.setSaturatedThreshold(0.0, 0.98);
    m.run();
    model_ = std::make_shared<Model>(std::move(m));
  } catch (const cv::Exception& e) {
    throw sim::Error(std::string("colour correction: the checker's colours admit no fit (") + e.what() + ")");
  }
}

double ColourCorrection::loss() const { return model_->ccm.getLoss(); }

Eigen::Vector3d ColourCorrection::apply(const Eigen::Vector3d& srgb) const {
  cv::Mat px(1, 1, CV_64FC3, cv::Scalar(srgb.x() / 255.0, srgb.y() / 255.0, srgb.z() / 255.0));
  const cv::Vec3d o = model_->ccm.infer(px).at<cv::Vec3d>(0);
  return {std::clamp(o[0], 0.0, 1.0) * 255.0, std::clamp(o[1], 0.0, 1.0) * 255.0, std::clamp(o[2], 0.0, 1.0) * 255.0};
}

sim::Image ColourCorrection::apply(const sim::Image& image) const {
  if (image.empty()) return image;
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data())), f, out8;
  rgb.convertTo(f, CV_64FC3, 1.0 / 255.0);
  cv::Mat out = model_->ccm.infer(f);
  out.convertTo(out8, CV_8UC3, 255.0);  // saturates
  sim::Image r;
  r.width = image.width;
  r.height = image.height;
  r.rgb.assign(out8.data, out8.data + out8.total() * 3);
  return r;
}

double delta_e76(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  cv::Mat m(1, 2, CV_32FC3), lab;
  m.at<cv::Vec3f>(0) = cv::Vec3f(float(a.x() / 255.0), float(a.y() / 255.0), float(a.z() / 255.0));
  m.at<cv::Vec3f>(1) = cv::Vec3f(float(b.x() / 255.0), float(b.y() / 255.0), float(b.z() / 255.0));
  cv::cvtColor(m, lab, cv::COLOR_RGB2Lab);  // float input: L in 0..100, sRGB gamma undone
  const cv::Vec3f d = lab.at<cv::Vec3f>(0) - lab.at<cv::Vec3f>(1);
  return std::sqrt(double(d.dot(d)));
}

double mean_delta_e76(const CheckerColours& a, const CheckerColours& b) {
  double s = 0;
  for (int i = 0; i < 24; ++i) s += delta_e76(a[i], b[i]);
  return s / 24.0;
}

}  // namespace tf::vision
