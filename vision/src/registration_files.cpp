// registration.hpp: the files registration reads and writes (layouts, camera.json) and the
// camera image loader. One layout parser for the sheet's registration.json and the frame's
// frame.json (registration_tags.cpp's), so the two can never drift apart.
#include <nlohmann/json.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"

namespace tf::vision {

namespace {

std::string read_text(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw sim::Error(path + ": cannot read " + what);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

const RegistrationTag* TagLayout::find(int id) const {
  for (const auto& t : tags)
    if (t.id == id) return &t;
  return nullptr;
}

TagLayout parse_tag_layout(const std::string& text, const std::string& source) {
  TagLayout layout;
  layout.source = source;
  layout.tags = parse_registration_json(text, source);
  std::set<int> seen;
  for (const auto& t : layout.tags) {
    if (t.id < 0 || t.id >= 587)  // tag36h11 has 587 codes
      throw sim::Error(source + ": tag id " + std::to_string(t.id) + " is not a tag36h11 code (0..586)");
    if (!seen.insert(t.id).second)
      throw sim::Error(source + ": tag id " + std::to_string(t.id) + " appears twice: every tag needs its own id");
  }
  if (layout.tags.empty()) throw sim::Error(source + ": \"tags\" is empty");
  return layout;
}

TagLayout load_tag_layout(const std::string& path) { return parse_tag_layout(read_text(path, "the tag layout"), path); }

std::string tag_layout_json(const TagLayout& layout) {
  nlohmann::json j;
  j["family"] = layout.family;
  j["tags"] = nlohmann::json::array();
  for (const auto& t : layout.tags)
    j["tags"].push_back({{"id", t.id}, {"center_mm", {t.center_mm.x(), t.center_mm.y()}}, {"size_mm", t.size_mm}, {"z_mm", t.z_mm}});
  return j.dump(2) + "\n";
}

CameraModel parse_camera(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw sim::Error(source + ": not valid JSON (" + e.what() + ")");
  }
  auto numbers = [&](const char* key, size_t n) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_array())
      throw sim::Error(source + ": \"" + key + "\" is missing (" + std::to_string(n) + " numbers): make camera.json with thermoform camera-calibrate");
    // Accept [a, b, ...] and nested rows [[a, b, c], ...].
    std::vector<double> v;
    for (const auto& e : j[key]) {
      if (e.is_array())
        for (const auto& x : e) v.push_back(x.is_number() ? x.get<double>() : NAN);
      else
        v.push_back(e.is_number() ? e.get<double>() : NAN);
    }
    if (v.size() != n) throw sim::Error(source + ": \"" + key + "\" needs " + std::to_string(n) + " numbers, has " + std::to_string(v.size()));
    for (double x : v)
      if (!std::isfinite(x)) throw sim::Error(source + ": \"" + key + "\" holds something that is not a finite number");
    return v;
  };
  CameraModel c;
  c.source = source;
  const auto k = numbers("camera_matrix", 9);
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) c.camera_matrix(r, q) = k[r * 3 + q];
  if (!(c.camera_matrix(0, 0) > 0 && c.camera_matrix(1, 1) > 0) || c.camera_matrix(2, 2) != 1 || c.camera_matrix(1, 0) != 0 ||
      c.camera_matrix(2, 0) != 0 || c.camera_matrix(2, 1) != 0)
    throw sim::Error(source + ": \"camera_matrix\" must be [fx, s, cx, 0, fy, cy, 0, 0, 1] with fx, fy > 0");
  const auto d = numbers("distortion_coefficients", 5);
  for (int i = 0; i < 5; ++i) c.distortion[i] = d[i];
  const auto s = numbers("image_size", 2);
  c.width = static_cast<int>(s[0]);
  c.height = static_cast<int>(s[1]);
  if (c.width <= 0 || c.height <= 0 || c.width != s[0] || c.height != s[1])
    throw sim::Error(source + ": \"image_size\" must be [width, height] in whole pixels");
  c.reprojection_error_px = j.value("reprojection_error_px", -1.0);
  c.views = j.value("views", 0);
  return c;
}

CameraModel load_camera(const std::string& path) { return parse_camera(read_text(path, "the camera calibration"), path); }

std::string camera_json(const CameraModel& c) {
  nlohmann::json j;
  j["camera_matrix"] = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) j["camera_matrix"].push_back(c.camera_matrix(r, q));
  j["distortion_coefficients"] = {c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]};
  j["distortion_model"] = "OpenCV: k1, k2, p1, p2, k3";
  j["image_size"] = {c.width, c.height};
  if (c.reprojection_error_px >= 0) j["reprojection_error_px"] = c.reprojection_error_px;
  if (c.views > 0) j["views"] = c.views;
  return j.dump(2) + "\n";
}

void check_image_size(const CameraModel& c, int width, int height, const std::string& image_name) {
  if (width == c.width && height == c.height) return;
  throw sim::Error(c.source + " is for " + std::to_string(c.width) + " x " + std::to_string(c.height) + " images, " +
                   image_name + " is " + std::to_string(width) + " x " + std::to_string(height) +
                   ": set the camera to the calibrated resolution or calibrate this one (thermoform camera-calibrate)");
}

sim::Image load_camera_image(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) throw sim::Error(path + ": cannot read this image (PNG, JPEG, TIFF, BMP are understood)");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  sim::Image im;
  im.width = rgb.cols;
  im.height = rgb.rows;
  im.source_path = path;
  im.rgb.resize(static_cast<size_t>(im.width) * im.height * 3);
  for (int r = 0; r < rgb.rows; ++r) std::memcpy(&im.rgb[static_cast<size_t>(r) * im.width * 3], rgb.ptr(r), im.width * 3);
  return im;
}

void save_camera_image(const sim::Image& rgb, const std::string& path) {
  if (rgb.empty()) throw sim::Error(path + ": nothing to write (empty image)");
  cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.rgb.data())), bgr;
  cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr);
  } catch (const cv::Exception&) {
  }
  if (!ok) throw sim::Error(path + ": cannot write the image (is the folder there and writable? is the extension .png or .jpg?)");
}

}  // namespace tf::vision
