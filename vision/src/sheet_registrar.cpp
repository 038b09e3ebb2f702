// registration.hpp: SheetRegistrar (detect, then estimate_offset), the mirror-image check, the
// correction in words and offset.json.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "grey_image.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"

namespace tf::vision {

namespace {

std::string mm(double v, int digits = 2) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

struct SheetRegistrar::Impl {
  CameraModel camera;
  TagLayout frame, sheet;
  RegistrationOptions options;
  TagDetector detector;
  Impl(CameraModel c, TagLayout f, TagLayout s, RegistrationOptions o)
      : camera(std::move(c)), frame(std::move(f)), sheet(std::move(s)), options(o), detector(o.detection) {}
};

SheetRegistrar::SheetRegistrar(CameraModel camera, TagLayout frame, TagLayout sheet, RegistrationOptions options) {
  for (const auto& t : frame.tags)
    if (sheet.find(t.id))
      throw sim::Error(frame.source + " and " + sheet.source + " both hold tag " + std::to_string(t.id) +
                       ": frame tags take ids from 100 up, the sheet's 0-99 (thermoform frame-template)");
  if (static_cast<int>(frame.tags.size()) < options.min_frame_tags)
    throw sim::Error(frame.source + ": " + std::to_string(frame.tags.size()) + " frame tags, at least " +
                     std::to_string(options.min_frame_tags) + " are needed for the camera's pose");
  if (static_cast<int>(sheet.tags.size()) < options.min_sheet_tags)
    throw sim::Error(sheet.source + ": " + std::to_string(sheet.tags.size()) + " sheet tags, at least " +
                     std::to_string(options.min_sheet_tags) + " are needed for the sheet's offset");
  impl_ = std::make_unique<Impl>(std::move(camera), std::move(frame), std::move(sheet), options);
}

SheetRegistrar::~SheetRegistrar() = default;
const CameraModel& SheetRegistrar::camera() const { return impl_->camera; }
const TagLayout& SheetRegistrar::frame() const { return impl_->frame; }
const TagLayout& SheetRegistrar::sheet() const { return impl_->sheet; }

RegistrationResult SheetRegistrar::register_image(const sim::Image& rgb) const {
  const Impl& m = *impl_;
  check_image_size(m.camera, rgb.width, rgb.height, rgb.source_path.empty() ? "the image" : rgb.source_path);
  const auto t0 = std::chrono::steady_clock::now();
  auto grey = grey_of(rgb);
  const auto dets = m.detector.detect(grey.data(), rgb.width, rgb.height, rgb.width);
  const double detect_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RegistrationResult r = estimate_offset(dets, m.camera, m.frame, m.sheet, m.options);
  r.detect_ms = detect_ms;
  if (r.ok || !m.options.try_mirrored || static_cast<int>(r.sheet_tags_used.size()) >= m.options.min_sheet_tags) return r;
  // Too few sheet tags. A mirror-image tag does not decode, so look at the mirror image: sheet
  // tags found there mean the sheet lies face down (seen through) or was printed mirrored.
  for (int y = 0; y < rgb.height; ++y) std::reverse(grey.begin() + static_cast<long>(y) * rgb.width, grey.begin() + static_cast<long>(y + 1) * rgb.width);
  const auto mirrored = m.detector.detect(grey.data(), rgb.width, rgb.height, rgb.width);
  int n = 0;
  for (const auto& d : mirrored)
    if (m.sheet.find(d.id)) ++n;
  if (n >= m.options.min_sheet_tags && n > static_cast<int>(r.sheet_tags_used.size())) {
    r.ok = false;
    r.placement = SheetPlacement::mirrored;
    r.error = "the sheet's tags read mirror-image (" + std::to_string(n) +
              " found in the mirrored view): the sheet lies face down, or the print was made for "
              "transfer paper (--process transfer-paper, mirrored) but printed straight on the sheet; turn the "
              "sheet over or reprint with --process direct";
  }
  return r;
}

RegistrationResult register_sheet(const sim::Image& rgb, const CameraModel& camera, const TagLayout& frame,
                                  const TagLayout& sheet, const RegistrationOptions& options) {
  return SheetRegistrar(camera, frame, sheet, options).register_image(rgb);
}

std::string RegistrationResult::correction_text() const {
  if (!ok) return error.empty() ? "no offset measured" : error;
  // Undo the offset: move by -d, turn by -rotation.
  const double show = 0.05;  // mm and deg below which a step is not worth saying
  std::vector<std::string> steps;
  std::string move;
  if (std::abs(dx_mm) >= show) move += mm(std::abs(dx_mm), 1) + " mm " + (dx_mm > 0 ? "left" : "right");
  if (std::abs(dy_mm) >= show)
    move += (move.empty() ? "" : " and ") + mm(std::abs(dy_mm), 1) + " mm " + (dy_mm > 0 ? "towards you" : "away from you");
  if (!move.empty()) steps.push_back("move the sheet " + move);
  if (std::abs(rotation_deg) >= show)
    steps.push_back(std::string(steps.empty() ? "turn the sheet " : "turn it ") + mm(std::abs(rotation_deg), 2) + " deg " +
                    (rotation_deg > 0 ? "clockwise" : "counter-clockwise"));
  if (steps.empty()) return "the sheet sits where the print expects it (within " + mm(std::max(max_displacement_mm, 0.01), 2) + " mm)";
  std::string s = steps[0];
  for (size_t i = 1; i < steps.size(); ++i) s += ", then " + steps[i];
  return s;
}

std::string offset_json(const RegistrationResult& r) {
  nlohmann::json j;
  j["ok"] = r.ok;
  j["error"] = r.error;
  j["placement"] = to_string(r.placement);
  j["dx_mm"] = r.dx_mm;
  j["dy_mm"] = r.dy_mm;
  j["rotation_deg"] = r.rotation_deg;
  j["uncertainty"] = {{"dx_mm", r.sigma_dx_mm}, {"dy_mm", r.sigma_dy_mm}, {"rotation_deg", r.sigma_rotation_deg}, {"meaning", "one standard deviation"}};
  j["max_displacement_mm"] = r.max_displacement_mm;
  j["correction"] = r.correction_text();
  j["convention"] =
      "a sheet point p (mm, origin at the sheet centre) lies at R(rotation_deg) p + (dx_mm, dy_mm) on the platform "
      "(origin under the sheet centre when the sheet sits where the print expects; x right, y away from the operator; "
      "rotation counter-clockwise seen from above)";
  j["rms_sheet_residual_mm"] = r.rms_sheet_residual_mm;
  j["frame_reprojection_px"] = r.frame_reprojection_px;
  j["frame_tags_used"] = r.frame_tags_used;
  j["sheet_tags_used"] = r.sheet_tags_used;
  j["frame_tags_missing"] = r.frame_tags_missing;
  j["sheet_tags_missing"] = r.sheet_tags_missing;
  j["unknown_tags"] = r.unknown_tags;
  j["residuals"] = nlohmann::json::array();
  for (const auto& t : r.residuals)
    j["residuals"].push_back({{"id", t.id},
                              {"kind", t.frame ? "frame" : "sheet"},
                              {t.frame ? "reprojection_px" : "residual_mm", t.residual},
                              {"used", t.used},
                              {t.frame ? "detected_px" : "measured_mm", {t.measured.x(), t.measured.y()}},
                              {t.frame ? "projected_px" : "fitted_mm", {t.expected.x(), t.expected.y()}}});
  j["warnings"] = r.warnings;
  j["detect_ms"] = r.detect_ms;
  j["estimate_ms"] = r.estimate_ms;
  return j.dump(2) + "\n";
}

}  // namespace tf::vision
