// registration_tags.hpp: tag36h11 codes rendered by the AprilTag library itself
// (apriltag_to_image), placed on a band inside the clamp frame.
#include "tf/vision/registration_tags.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "tf/sim/error.hpp"

namespace tf::vision {

namespace {

struct FamilyDeleter {
  void operator()(apriltag_family_t* f) const { tag36h11_destroy(f); }
};
struct ImageDeleter {
  void operator()(image_u8_t* im) const { image_u8_destroy(im); }
};

// Tag geometry in modules: the black square spans width_at_border modules (8 for tag36h11),
// the drawn image total_width (10: one white module around it).
constexpr double kBlackModules = 8.0, kTotalModules = 10.0;

double total_edge_mm(const TagLayoutOptions& o) { return o.size_mm * kTotalModules / kBlackModules; }

// Evenly spaced positions from a to b inclusive with spacing <= max_step.
std::vector<double> spaced(double a, double b, double max_step) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a) / max_step - 1e-9)));
  std::vector<double> v;
  for (int i = 0; i <= n; ++i) v.push_back(a + (b - a) * i / n);
  return v;
}

}  // namespace

SheetRect visible_area(double w, double l, const TagLayoutOptions& o) {
  return {-w / 2 + o.clamp_overlap_mm, -l / 2 + o.clamp_overlap_mm, w / 2 - o.clamp_overlap_mm, l / 2 - o.clamp_overlap_mm};
}

SheetRect forming_area(double w, double l, const TagLayoutOptions& o) {
  const double inset = o.clamp_overlap_mm + o.gap_mm + total_edge_mm(o) + o.gap_mm;
  return {-w / 2 + inset, -l / 2 + inset, w / 2 - inset, l / 2 - inset};
}

std::vector<RegistrationTag> layout_registration_tags(double w, double l, const TagLayoutOptions& o) {
  if (!(o.size_mm > 0) || !(o.max_spacing_mm > 0) || o.clamp_overlap_mm < 0 || o.gap_mm < 0)
    throw sim::Error("registration tags: size, spacing, clamp overlap and gap must be positive");
  const SheetRect fa = forming_area(w, l, o);
  if (fa.width() <= 0 || fa.height() <= 0)
    throw sim::Error("registration tags: a " + std::to_string(w) + " x " + std::to_string(l) +
                     " mm sheet leaves no forming area inside a clamp overlap of " + std::to_string(o.clamp_overlap_mm) +
                     " mm and " + std::to_string(o.size_mm) + " mm tags: use a larger sheet or smaller tags");
  // Tag centres on the band's centre line.
  const double inset = o.clamp_overlap_mm + o.gap_mm + 0.5 * total_edge_mm(o);
  const double x0 = -w / 2 + inset, x1 = w / 2 - inset, y0 = -l / 2 + inset, y1 = l / 2 - inset;
  const double step = std::max(o.max_spacing_mm, total_edge_mm(o) + o.gap_mm);
  std::vector<Eigen::Vector2d> pts;
  for (double x : spaced(x0, x1, step)) pts.emplace_back(x, y0);                       // near edge, left to right
  auto ys = spaced(y0, y1, step);
  for (size_t i = 1; i < ys.size(); ++i) pts.emplace_back(x1, ys[i]);                  // right edge, upwards
  auto xs = spaced(x0, x1, step);
  for (size_t i = xs.size() - 1; i-- > 0;) pts.emplace_back(xs[i], y1);               // far edge, right to left
  for (size_t i = ys.size() - 1; i-- > 1;) pts.emplace_back(x0, ys[i]);               // left edge, downwards
  if (pts.size() > static_cast<size_t>(kFirstMachineTagId))
    throw sim::Error("registration tags: the sheet would need " + std::to_string(pts.size()) +
                     " tags but sheet ids end at 99: raise max_spacing_mm");
  std::vector<RegistrationTag> tags;
  for (size_t i = 0; i < pts.size(); ++i) tags.push_back({static_cast<int>(i), pts[i], o.size_mm});
  return tags;
}

void draw_registration_tags(sim::Image& print, const sim::PrintGeometry& g, const std::vector<RegistrationTag>& tags) {
  std::unique_ptr<apriltag_family_t, FamilyDeleter> fam(tag36h11_create());
  for (const RegistrationTag& t : tags) {
    if (t.id < 0 || t.id >= static_cast<int>(fam->ncodes))
      throw sim::Error("registration tags: id " + std::to_string(t.id) + " is not a tag36h11 code (0.." +
                       std::to_string(fam->ncodes - 1) + ")");
    std::unique_ptr<image_u8_t, ImageDeleter> code(apriltag_to_image(fam.get(), t.id));
    const int n = code->width;  // total_width modules
    const double module_mm = t.size_mm / fam->width_at_border;
    const double half = 0.5 * n * module_mm;
    const double left = t.center_mm.x() - half, top = t.center_mm.y() + half;
    const Eigen::Vector2d p0 = g.pixel_of_mm({left, top}), p1 = g.pixel_of_mm({left + 2 * half, top - 2 * half});
    const int c0 = std::max(0, static_cast<int>(std::floor(p0.x()))), c1 = std::min(g.width_px - 1, static_cast<int>(std::ceil(p1.x())));
    const int r0 = std::max(0, static_cast<int>(std::floor(p0.y()))), r1 = std::min(g.height_px - 1, static_cast<int>(std::ceil(p1.y())));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) {
        const Eigen::Vector2d q = g.pixel_centre_mm(c, r);
        const int mi = static_cast<int>(std::floor((q.x() - left) / module_mm));
        const int mj = static_cast<int>(std::floor((top - q.y()) / module_mm));  // module row from the top
        if (mi < 0 || mj < 0 || mi >= n || mj >= n) continue;
        const std::uint8_t v = code->buf[mj * code->stride + mi];
        std::uint8_t* px = &print.rgb[(static_cast<size_t>(r) * print.width + c) * 3];
        px[0] = px[1] = px[2] = v;
      }
  }
}

std::string registration_json(const std::vector<RegistrationTag>& tags, double w, double l, bool mirrored) {
  nlohmann::json j;
  j["family"] = "tag36h11";
  j["sheet_width_mm"] = w;
  j["sheet_length_mm"] = l;
  j["mirrored_print"] = mirrored;
  j["coordinates"] = "mm on the sheet after transfer, origin at the sheet centre, x right, y away from the operator";
  j["tags"] = nlohmann::json::array();
  for (const auto& t : tags)
  {
    nlohmann::json e = {{"id", t.id}, {"center_mm", {t.center_mm.x(), t.center_mm.y()}}, {"size_mm", t.size_mm}};
    if (t.z_mm != 0) e["z_mm"] = t.z_mm;  // frame tags; the sheet's own tags lie in its plane
    j["tags"].push_back(e);
  }
  return j.dump(2) + "\n";
}

std::vector<RegistrationTag> parse_registration_json(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw sim::Error(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("family", std::string()) != "tag36h11")
    throw sim::Error(source + ": \"family\" must be \"tag36h11\"");
  if (!j.contains("tags") || !j["tags"].is_array()) throw sim::Error(source + ": \"tags\" must be an array");
  std::vector<RegistrationTag> tags;
  for (size_t i = 0; i < j["tags"].size(); ++i) {
    const auto& t = j["tags"][i];
    const std::string where = source + ": tags[" + std::to_string(i) + "]";
    if (!t.is_object() || !t.contains("id") || !t["id"].is_number_integer()) throw sim::Error(where + ": \"id\" must be an integer");
    if (!t.contains("center_mm") || !t["center_mm"].is_array() || t["center_mm"].size() != 2 ||
        !t["center_mm"][0].is_number() || !t["center_mm"][1].is_number())
      throw sim::Error(where + ": \"center_mm\" must be [x, y] in mm");
    if (!t.contains("size_mm") || !t["size_mm"].is_number() || !(t["size_mm"].get<double>() > 0))
      throw sim::Error(where + ": \"size_mm\" must be a positive number");
    if (t.contains("z_mm") && !t["z_mm"].is_number()) throw sim::Error(where + ": \"z_mm\" must be a number (mm above the sheet plane)");
    tags.push_back({t["id"].get<int>(), {t["center_mm"][0].get<double>(), t["center_mm"][1].get<double>()},
                    t["size_mm"].get<double>(), t.value("z_mm", 0.0)});
  }
  return tags;
}

}  // namespace tf::vision
