// calibration_pattern.hpp: noise by upsampling Gaussian white noise on coarse grids (cubic
// interpolation keeps it smooth at each scale), marks drawn on top at the print geometry.
#include "tf/vision/calibration_pattern.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tf/sim/error.hpp"

namespace tf::vision {

namespace {

constexpr int kCheckerColumns = 6, kCheckerRows = 4;
constexpr double kTagTotalOverBlack = 10.0 / 8.0;  // tag36h11: white module around the 8-module square
constexpr double kCheckerWhiteMarginMm = 3.0;      // white around the board so the detector sees its edge

std::string mm(double v) { return std::to_string(v) + " mm"; }

// One channel: the sum over feature sizes of unit Gaussian noise on a grid of that cell size,
// each weighted equally after upsampling, normalised to mean 128 and standard deviation 48.
cv::Mat noise_channel(const PatternLayout& L, const std::vector<double>& cells_mm, cv::RNG& rng) {
  const int w = L.geometry.width_px, h = L.geometry.height_px;
  cv::Mat sum = cv::Mat::zeros(h, w, CV_32F);
  for (double cell : cells_mm) {
    const int gw = std::max(2, static_cast<int>(std::ceil(L.sheet_width_mm / cell))),
              gh = std::max(2, static_cast<int>(std::ceil(L.sheet_length_mm / cell)));
    cv::Mat grid(gh, gw, CV_32F), up;
    rng.fill(grid, cv::RNG::NORMAL, 0.0, 1.0);
    cv::resize(grid, up, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
    cv::Scalar mean, sd;
    cv::meanStdDev(up, mean, sd);
    sum += (up - mean[0]) / std::max(1e-6, sd[0]);
  }
  cv::Scalar mean, sd;
  cv::meanStdDev(sum, mean, sd);
  cv::Mat out;
  sum.convertTo(out, CV_8U, 48.0 / std::max(1e-6, sd[0]), 128.0 - 48.0 * mean[0] / std::max(1e-6, sd[0]));
  return out;
}

void fill_rect_mm(sim::Image& im, const sim::PrintGeometry& g, double x0, double y0, double x1, double y1,
                  const Eigen::Vector3d& rgb) {
  const Eigen::Vector2d a = g.pixel_of_mm({x0, y1}), b = g.pixel_of_mm({x1, y0});
  // Pixels whose centres fall inside (pixel_of_mm puts centres at .5).
  const int c0 = std::max(0, static_cast<int>(std::ceil(a.x() - 0.5))), c1 = std::min(g.width_px, static_cast<int>(std::ceil(b.x() - 0.5)));
  const int r0 = std::max(0, static_cast<int>(std::ceil(a.y() - 0.5))), r1 = std::min(g.height_px, static_cast<int>(std::ceil(b.y() - 0.5)));
  for (int r = r0; r < r1; ++r)
    for (int c = c0; c < c1; ++c) {
      std::uint8_t* p = &im.rgb[(static_cast<size_t>(r) * im.width + c) * 3];
      for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(std::clamp(rgb[k], 0.0, 255.0)));
    }
}

nlohmann::json xy(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

Eigen::Vector2d read_xy(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    throw sim::Error(where + " must be [x, y] in mm");
  return {j[0].get<double>(), j[1].get<double>()};
}

double read_number(const nlohmann::json& j, const char* key, const std::string& source) {
  if (!j.contains(key) || !j[key].is_number()) throw sim::Error(source + ": \"" + key + "\" must be a number");
  return j[key].get<double>();
}

}  // namespace

const std::array<CheckerPatch, 24>& colour_checker_reference() {
  static const std::array<CheckerPatch, 24> ref = [] {
    const char* names[24] = {"dark skin", "light skin", "blue sky", "foliage", "blue flower", "bluish green",
                             "orange", "purplish blue", "moderate red", "purple", "yellow green", "orange yellow",
                             "blue", "green", "red", "yellow", "magenta", "cyan",
                             "white 9.5", "neutral 8", "neutral 6.5", "neutral 5", "neutral 3.5", "black 2"};
    const int srgb[24][3] = {{115, 82, 68},   {194, 150, 130}, {98, 122, 157},  {87, 108, 67},   {133, 128, 177}, {103, 189, 170},
                             {214, 126, 44},  {80, 91, 166},   {193, 90, 99},   {94, 60, 108},   {157, 188, 64},  {224, 163, 46},
                             {56, 61, 150},   {70, 148, 73},   {175, 54, 60},   {231, 199, 31},  {187, 86, 149},  {8, 133, 161},
                             {243, 243, 242}, {200, 200, 200}, {160, 160, 160}, {122, 122, 121}, {85, 85, 85},    {52, 52, 52}};
    std::array<CheckerPatch, 24> a;
    for (int i = 0; i < 24; ++i) a[i] = {i, names[i], {0, 0}, {double(srgb[i][0]), double(srgb[i][1]), double(srgb[i][2])}};
    return a;
  }();
  return ref;
}

PatternLayout pattern_layout(const PatternOptions& o) {
  if (!(o.tag_size_mm > 0 && o.patch_mm > 0 && o.patch_gap_mm > 0 && o.mark_gap_mm >= 0 && o.clamp_overlap_mm >= 0))
    throw sim::Error("pattern: tag size, patch size and gaps must be positive");
  for (const auto& cells : o.noise_cells_mm)
    for (double c : cells)
      if (!(c > 0)) throw sim::Error("pattern: noise feature sizes must be positive");
  PatternLayout L;
  L.sheet_width_mm = o.sheet_width_mm;
  L.sheet_length_mm = o.sheet_length_mm;
  L.dpi = o.dpi;
  L.clamp_overlap_mm = o.clamp_overlap_mm;
  L.seed = o.seed;
  L.geometry = sim::PrintGeometry::for_sheet(o.sheet_width_mm, o.sheet_length_mm, o.dpi);
  const double w = o.sheet_width_mm, l = o.sheet_length_mm;
  const double tag_total = o.tag_size_mm * kTagTotalOverBlack;
  const double inset = o.clamp_overlap_mm + o.mark_gap_mm + 0.5 * tag_total;
  const Eigen::Vector2d corners[4] = {{-w / 2 + inset, -l / 2 + inset}, {w / 2 - inset, -l / 2 + inset},
                                      {w / 2 - inset, l / 2 - inset}, {-w / 2 + inset, l / 2 - inset}};
  for (int i = 0; i < 4; ++i) L.tags.push_back({i, corners[i], o.tag_size_mm});

  CheckerLayout& C = L.checker;
  C.patch_mm = o.patch_mm;
  C.gap_mm = o.patch_gap_mm;
  C.board_width_mm = kCheckerColumns * o.patch_mm + (kCheckerColumns + 1) * o.patch_gap_mm;
  C.board_height_mm = kCheckerRows * o.patch_mm + (kCheckerRows + 1) * o.patch_gap_mm;
  const double board_bottom = -l / 2 + o.clamp_overlap_mm + o.mark_gap_mm + kCheckerWhiteMarginMm;
  C.center_mm = {0.0, board_bottom + 0.5 * C.board_height_mm};
  const double room = w - 2 * (o.clamp_overlap_mm + o.mark_gap_mm + tag_total + o.mark_gap_mm);
  const double band = std::max(tag_total, C.board_height_mm + 2 * kCheckerWhiteMarginMm);
  L.forming_area = {-w / 2 + o.clamp_overlap_mm + o.mark_gap_mm + tag_total + o.mark_gap_mm,
                    -l / 2 + o.clamp_overlap_mm + o.mark_gap_mm + band + o.mark_gap_mm,
                    w / 2 - (o.clamp_overlap_mm + o.mark_gap_mm + tag_total + o.mark_gap_mm),
                    l / 2 - (o.clamp_overlap_mm + o.mark_gap_mm + tag_total + o.mark_gap_mm)};
  if (C.board_width_mm + 2 * kCheckerWhiteMarginMm > room || L.forming_area.width() <= 0 || L.forming_area.height() <= 0)
    throw sim::Error("pattern: a " + mm(w) + " x " + mm(l) + " sheet has no room for the corner tags, the " +
                     mm(C.board_width_mm) + " wide colour checker and a forming area: use a larger sheet or smaller "
                     "--patch-mm / tags");
  for (const CheckerPatch& ref : colour_checker_reference()) {
    CheckerPatch p = ref;
    const int col = ref.index % kCheckerColumns, row = ref.index / kCheckerColumns;  // row 0 at the top (+y)
    p.center_mm = {C.center_mm.x() - 0.5 * C.board_width_mm + o.patch_gap_mm + col * (o.patch_mm + o.patch_gap_mm) + 0.5 * o.patch_mm,
                   C.center_mm.y() + 0.5 * C.board_height_mm - o.patch_gap_mm - row * (o.patch_mm + o.patch_gap_mm) - 0.5 * o.patch_mm};
    C.patches.push_back(p);
  }
  return L;
}

sim::Image render_pattern(const PatternLayout& L, const PatternOptions& o) {
  const sim::PrintGeometry& g = L.geometry;
  cv::RNG rng(L.seed);
  std::vector<cv::Mat> ch;
  for (int k = 0; k < 3; ++k) ch.push_back(noise_channel(L, o.noise_cells_mm[k], rng));
  cv::Mat rgb;
  cv::merge(ch, rgb);
  sim::Image im;
  im.width = g.width_px;
  im.height = g.height_px;
  im.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  const CheckerLayout& C = L.checker;
  const double hw = 0.5 * C.board_width_mm, hh = 0.5 * C.board_height_mm, m = kCheckerWhiteMarginMm;
  fill_rect_mm(im, g, C.center_mm.x() - hw - m, C.center_mm.y() - hh - m, C.center_mm.x() + hw + m, C.center_mm.y() + hh + m, {255, 255, 255});
  fill_rect_mm(im, g, C.center_mm.x() - hw, C.center_mm.y() - hh, C.center_mm.x() + hw, C.center_mm.y() + hh, {0, 0, 0});
  for (const CheckerPatch& p : C.patches)
    fill_rect_mm(im, g, p.center_mm.x() - 0.5 * C.patch_mm, p.center_mm.y() - 0.5 * C.patch_mm,
                 p.center_mm.x() + 0.5 * C.patch_mm, p.center_mm.y() + 0.5 * C.patch_mm, p.srgb);
  draw_registration_tags(im, g, L.tags);
  return im;
}

std::string pattern_json(const PatternLayout& L) {
  nlohmann::json j;
  j["kind"] = "thermoform calibration pattern";
  j["coordinates"] = "mm on the sheet after transfer, origin at the sheet centre, x right, y away from the operator; "
                     "pixel row 0 at y = +sheet_length_mm / 2";
  j["sheet_width_mm"] = L.sheet_width_mm;
  j["sheet_length_mm"] = L.sheet_length_mm;
  j["clamp_overlap_mm"] = L.clamp_overlap_mm;
  j["dpi"] = L.dpi;
  j["width_px"] = L.geometry.width_px;
  j["height_px"] = L.geometry.height_px;
  j["seed"] = L.seed;
  j["tag_family"] = "tag36h11";
  j["tags"] = nlohmann::json::array();
  for (const auto& t : L.tags) j["tags"].push_back({{"id", t.id}, {"center_mm", xy(t.center_mm)}, {"size_mm", t.size_mm}});
  nlohmann::json c;
  c["type"] = "MCC24";
  c["center_mm"] = xy(L.checker.center_mm);
  c["patch_mm"] = L.checker.patch_mm;
  c["gap_mm"] = L.checker.gap_mm;
  c["board_mm"] = {L.checker.board_width_mm, L.checker.board_height_mm};
  c["patches"] = nlohmann::json::array();
  for (const auto& p : L.checker.patches)
    c["patches"].push_back({{"index", p.index}, {"name", p.name}, {"center_mm", xy(p.center_mm)},
                            {"srgb", {p.srgb.x(), p.srgb.y(), p.srgb.z()}}});
  j["checker"] = c;
  const SheetRect& f = L.forming_area;
  j["forming_area_mm"] = {{"min", {f.x0, f.y0}}, {"max", {f.x1, f.y1}}};
  return j.dump(2) + "\n";
}

PatternLayout parse_pattern_json(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw sim::Error(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || j.value("kind", std::string()) != "thermoform calibration pattern")
    throw sim::Error(source + ": not a calibration pattern layout (\"kind\" must be \"thermoform calibration pattern\"); "
                     "make one with `thermoform pattern`");
  PatternLayout L;
  L.sheet_width_mm = read_number(j, "sheet_width_mm", source);
  L.sheet_length_mm = read_number(j, "sheet_length_mm", source);
  L.clamp_overlap_mm = read_number(j, "clamp_overlap_mm", source);
  L.dpi = read_number(j, "dpi", source);
  L.seed = j.value("seed", std::uint64_t{0});
  L.geometry = sim::PrintGeometry::for_sheet(L.sheet_width_mm, L.sheet_length_mm, L.dpi);
  if (!j.contains("tags") || !j["tags"].is_array() || j["tags"].empty()) throw sim::Error(source + ": \"tags\" must be a non-empty array");
  for (size_t i = 0; i < j["tags"].size(); ++i) {
    const auto& t = j["tags"][i];
    const std::string where = source + ": tags[" + std::to_string(i) + "]";
    if (!t.is_object() || !t.contains("id") || !t["id"].is_number_integer()) throw sim::Error(where + ": \"id\" must be an integer");
    if (!t.contains("size_mm") || !t["size_mm"].is_number() || !(t["size_mm"].get<double>() > 0))
      throw sim::Error(where + ": \"size_mm\" must be a positive number");
    L.tags.push_back({t["id"].get<int>(), read_xy(t.value("center_mm", nlohmann::json()), where + ": \"center_mm\""), t["size_mm"].get<double>()});
  }
  if (!j.contains("checker") || !j["checker"].is_object()) throw sim::Error(source + ": \"checker\" must be an object");
  const auto& c = j["checker"];
  L.checker.center_mm = read_xy(c.value("center_mm", nlohmann::json()), source + ": checker.center_mm");
  L.checker.patch_mm = read_number(c, "patch_mm", source + ": checker");
  L.checker.gap_mm = read_number(c, "gap_mm", source + ": checker");
  const Eigen::Vector2d board = read_xy(c.value("board_mm", nlohmann::json()), source + ": checker.board_mm");
  L.checker.board_width_mm = board.x();
  L.checker.board_height_mm = board.y();
  if (!c.contains("patches") || !c["patches"].is_array() || c["patches"].size() != 24)
    throw sim::Error(source + ": checker.patches must hold the 24 patches");
  for (size_t i = 0; i < 24; ++i) {
    const auto& p = c["patches"][i];
    const std::string where = source + ": checker.patches[" + std::to_string(i) + "]";
    if (!p.is_object() || !p.contains("srgb") || !p["srgb"].is_array() || p["srgb"].size() != 3)
      throw sim::Error(where + ": \"srgb\" must be [r, g, b] in 0..255");
    CheckerPatch q;
    q.index = static_cast<int>(i);
    q.name = p.value("name", std::string());
    q.center_mm = read_xy(p.value("center_mm", nlohmann::json()), where + ": \"center_mm\"");
    for (int k = 0; k < 3; ++k) {
      if (!p["srgb"][k].is_number()) throw sim::Error(where + ": \"srgb\" must be [r, g, b] in 0..255");
      q.srgb[k] = p["srgb"][k].get<double>();
    }
    L.checker.patches.push_back(q);
  }
  if (j.contains("forming_area_mm")) {
    const auto& f = j["forming_area_mm"];
    const Eigen::Vector2d a = read_xy(f.value("min", nlohmann::json()), source + ": forming_area_mm.min"),
                          b = read_xy(f.value("max", nlohmann::json()), source + ": forming_area_mm.max");
    L.forming_area = {a.x(), a.y(), b.x(), b.y()};
  }
  return L;
}

}  // namespace tf::vision
