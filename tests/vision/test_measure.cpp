// measure end to end without a physical part. The formed sheet is analytic (chosen over a
// simulated sheet to keep the test within seconds): a smooth dome z = H (1 - r^2/R^2)^2 over
// the sheet centre, the material pulled outwards by a smooth radial map q(X) = X + d(X) that
// vanishes in the rim, so every flat sheet point X has a known 3D position. The scan is that
// surface on a grid, textured with the pattern through the known map in an atlas of two
// charts of its own (rotated, mirrored, scaled differently), lit unevenly, colour-cast,
// blurred and noisy, written as OBJ + MTL + PNG, moved into a scanner frame of its own, and
// read back. The measured 3D positions (in the mold's frame) must match the known ones.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/vision/calibration_pattern.hpp"
#include "tf/vision/measure.hpp"
#include "vision_test_images.hpp"

using namespace tf::vision;
namespace fs = std::filesystem;

namespace {

constexpr double kDomeHeightMm = 24.0, kDomeRadiusMm = 40.0;    // the mold
constexpr double kPullMm = 0.22, kPullRadiusMm = 62.0;           // the material's outward pull
const Eigen::Vector2d kMoldCentre(30.0, -20.0);                  // the mold file's frame
constexpr double kMoldBaseZ = 5.0;

double dome(const Eigen::Vector2d& q) {
  const double t = 1.0 - q.squaredNorm() / (kDomeRadiusMm * kDomeRadiusMm);
  return t > 0 ? kDomeHeightMm * t * t : 0.0;
}
Eigen::Vector2d pull(const Eigen::Vector2d& X) {
  const double t = 1.0 - X.squaredNorm() / (kPullRadiusMm * kPullRadiusMm);
  return t > 0 ? Eigen::Vector2d(kPullMm * t * t * X) : Eigen::Vector2d(0, 0);
}
Eigen::Vector2d material_of(const Eigen::Vector2d& q) {  // X with X + pull(X) = q
  Eigen::Vector2d X = q;
  for (int i = 0; i < 40; ++i) X = q - pull(X);
  return X;
}
// The known formed position of flat sheet point X, in the mold file's frame.
Eigen::Vector3d formed_mm(const Eigen::Vector2d& X) {
  const Eigen::Vector2d q = X + pull(X);
  return {q.x() + kMoldCentre.x(), q.y() + kMoldCentre.y(), kMoldBaseZ + dome(q)};
}

struct Fixture {
  PatternOptions po;
  PatternLayout layout;
  tf::sim::Image pattern;
  fs::path dir;
  tf::sim::Mesh mold;
  Eigen::Isometry3d scanner;  // mold frame -> the scanner's frame the OBJ is written in
};

// Which chart of the atlas a surface point q (sheet mm, relative to the centre) is in, and
// its UV there; and back.
Eigen::Vector2d chart_uv(const Eigen::Vector2d& q, int chart, double half) {
  if (chart == 0) return {0.01 + 0.48 * (q.y() + half) / (2 * half), 0.02 + 0.96 * (q.x() + half) / half};
  return {0.51 + 0.48 * (half - q.y()) / (2 * half), 0.02 + 0.96 * q.x() / half};
}
bool chart_q(const Eigen::Vector2d& uv, double half, Eigen::Vector2d& q) {
  if (uv.x() >= 0.01 && uv.x() <= 0.49) {
    q = {(uv.y() - 0.02) / 0.96 * half - half, (uv.x() - 0.01) / 0.48 * 2 * half - half};
    return q.x() >= -half - 1 && q.x() <= 0.5;
  }
  if (uv.x() >= 0.51 && uv.x() <= 0.99) {
    q = {(uv.y() - 0.02) / 0.96 * half, half - (uv.x() - 0.51) / 0.48 * 2 * half};
    return q.x() >= -0.5 && q.x() <= half + 1;
  }
  return false;
}

// Writes the synthetic scan; options let the bad-input tests spoil parts of its texture.
struct ScanSpoil {
  bool hide_checker = false;
  std::vector<int> hide_tags;
};

fs::path write_scan(const Fixture& fx, const std::string& name, const ScanSpoil& spoil = {}) {
  const PatternLayout& L = fx.layout;
  const double half = 0.5 * L.sheet_width_mm - L.clamp_overlap_mm;  // the scan covers the visible sheet
  const double step = 2.0;
  const int n = static_cast<int>(std::round(2 * half / step));
  tf::sim::Mesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const Eigen::Vector2d q(-half + i * step, -half + j * step);
      const Eigen::Vector3d p = fx.scanner * Eigen::Vector3d(q.x() + kMoldCentre.x(), q.y() + kMoldCentre.y(), kMoldBaseZ + dome(q));
      m.V.row(j * (n + 1) + i) = 1e-3 * p.transpose();
    }
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      faces.emplace_back(a, b, d);
      faces.emplace_back(a, d, c);
    }
  m.F.resize(faces.size(), 3);
  m.FUV.resize(faces.size(), 3);
  std::vector<Eigen::Vector2d> uvs;
  for (size_t f = 0; f < faces.size(); ++f) {
    m.F.row(f) = faces[f].transpose();
    Eigen::Vector2d qs[3];
    for (int k = 0; k < 3; ++k) {
      const int v = faces[f][k];
      qs[k] = {-half + (v % (n + 1)) * step, -half + (v / (n + 1)) * step};
    }
    const int chart = (qs[0].x() + qs[1].x() + qs[2].x()) / 3 < 0 ? 0 : 1;
    for (int k = 0; k < 3; ++k) {
      uvs.push_back(chart_uv(qs[k], chart, half));
      m.FUV(f, k) = static_cast<int>(uvs.size()) - 1;
    }
  }
  m.UV.resize(uvs.size(), 2);
  for (size_t i = 0; i < uvs.size(); ++i) m.UV.row(i) = uvs[i].transpose();

  // The texture: each texel's surface point, its material point, the pattern's colour there,
  // lit by a light from the side (the dome's far flank darker) and across the part.
  const int tw = 2048, th = 1024;
  cv::Mat pat = test_images::rgb_mat(fx.pattern), tex(th, tw, CV_32FC3, cv::Scalar(90, 90, 90));
  cv::Mat pat_spoiled = pat.clone();
  auto paint_mm = [&](Eigen::Vector2d c, double hw, double hh) {
    const Eigen::Vector2d a = L.geometry.pixel_of_mm({c.x() - hw, c.y() + hh}), b = L.geometry.pixel_of_mm({c.x() + hw, c.y() - hh});
    cv::rectangle(pat_spoiled, cv::Point(int(a.x()), int(a.y())), cv::Point(int(b.x()), int(b.y())), cv::Scalar(140, 120, 100), cv::FILLED);
  };
  if (spoil.hide_checker) paint_mm(L.checker.center_mm, 0.5 * L.checker.board_width_mm + 4, 0.5 * L.checker.board_height_mm + 4);
  for (int id : spoil.hide_tags) paint_mm(L.tags[id].center_mm, 0.7 * L.tags[id].size_mm, 0.7 * L.tags[id].size_mm);
  const Eigen::Vector3d light = Eigen::Vector3d(0.5, 0.3, 1.0).normalized();
  for (int r = 0; r < th; ++r)
    for (int c = 0; c < tw; ++c) {
      Eigen::Vector2d q;
      if (!chart_q({(c + 0.5) / tw, 1.0 - (r + 0.5) / th}, half, q)) continue;
      const Eigen::Vector2d X = material_of(q);
      const Eigen::Vector2d px = L.geometry.pixel_of_mm(X) - Eigen::Vector2d(0.5, 0.5);
      const int c0 = std::clamp(int(std::floor(px.x())), 0, pat.cols - 2), r0 = std::clamp(int(std::floor(px.y())), 0, pat.rows - 2);
      const float fx = float(std::clamp(px.x() - c0, 0.0, 1.0)), fy = float(std::clamp(px.y() - r0, 0.0, 1.0));
      cv::Vec3f col = cv::Vec3f(pat_spoiled.at<cv::Vec3b>(r0, c0)) * ((1 - fx) * (1 - fy)) +
                      cv::Vec3f(pat_spoiled.at<cv::Vec3b>(r0, c0 + 1)) * (fx * (1 - fy)) +
                      cv::Vec3f(pat_spoiled.at<cv::Vec3b>(r0 + 1, c0)) * ((1 - fx) * fy) +
                      cv::Vec3f(pat_spoiled.at<cv::Vec3b>(r0 + 1, c0 + 1)) * (fx * fy);
      const double e = 1e-3, gx = (dome(q + Eigen::Vector2d(e, 0)) - dome(q - Eigen::Vector2d(e, 0))) / (2 * e),
                   gy = (dome(q + Eigen::Vector2d(0, e)) - dome(q - Eigen::Vector2d(0, e))) / (2 * e);
      const double shade = 0.35 + 0.65 * std::max(0.0, Eigen::Vector3d(-gx, -gy, 1).normalized().dot(light)) / light.z();
      const double across = 0.8 + 0.3 * (q.x() + half) / (2 * half);
      const cv::Vec3f cast(1.10f, 0.94f, 0.80f);
      for (int k = 0; k < 3; ++k) tex.at<cv::Vec3f>(r, c)[k] = float(col[k] * cast[k] * shade * across + 4.0);
    }
  cv::GaussianBlur(tex, tex, cv::Size(), 0.9);
  cv::Mat noise(tex.size(), CV_32FC3);
  cv::RNG(17).fill(noise, cv::RNG::NORMAL, 0, 2.5);
  tex += noise;
  cv::Mat tex8;
  tex.convertTo(tex8, CV_8UC3);
  const fs::path png = fx.dir / (name + ".png"), obj = fx.dir / (name + ".obj");
  tf::sim::write_png(test_images::image_of(tex8), png.string());
  tf::sim::ObjWriteOptions wo;
  wo.texture_path = png.filename().string();
  tf::sim::write_obj(m, obj.string(), wo);
  return obj;
}

const Fixture& fixture() {
  static const Fixture fx = [] {
    Fixture f;
    f.po.sheet_width_mm = f.po.sheet_length_mm = 220;
    f.po.dpi = 100;
    f.po.seed = 5;
    f.layout = pattern_layout(f.po);
    f.pattern = render_pattern(f.layout, f.po);
    f.dir = fs::temp_directory_path() / ("tf_measure_" + std::to_string(::getpid()));
    fs::create_directories(f.dir);
    // The mold: the dome over its footprint, in its own file's frame.
    const int n = 40;
    f.mold.V.resize((n + 1) * (n + 1), 3);
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const Eigen::Vector2d q(-kDomeRadiusMm + 2 * kDomeRadiusMm * i / n, -kDomeRadiusMm + 2 * kDomeRadiusMm * j / n);
        f.mold.V.row(j * (n + 1) + i) << 1e-3 * (q.x() + kMoldCentre.x()), 1e-3 * (q.y() + kMoldCentre.y()), 1e-3 * (kMoldBaseZ + dome(q));
      }
    f.scanner = Eigen::Translation3d(-412.0, 77.0, 250.0) * Eigen::AngleAxisd(0.35, Eigen::Vector3d(0.3, -0.5, 1.0).normalized());
    return f;
  }();
  return fx;
}

struct Measured {
  MeasureResult result;
  double mean_error_mm = 0, max_error_mm = 0;
  int formed_points = 0, formed_measured = 0;
};

Measured run(const fs::path& obj) {
  const Fixture& fx = fixture();
  Measured m;
  const tf::sim::Mesh scan = tf::sim::load_model(obj.string());
  m.result = measure_scan(scan, fx.pattern, fx.layout, mold_frame(fx.mold, 0.0));
  double sum = 0;
  for (const MeasuredPoint& p : m.result.points) {
    if (p.flat_mm.norm() > kPullRadiusMm || p.confidence < 0.5) continue;  // the formed area
    const double e = (p.position_mm - formed_mm(p.flat_mm)).norm();
    sum += e;
    m.max_error_mm = std::max(m.max_error_mm, e);
    ++m.formed_measured;
  }
  m.mean_error_mm = m.formed_measured ? sum / m.formed_measured : 1e9;
  for (double y = -kPullRadiusMm; y <= kPullRadiusMm; y += 2.0)
    for (double x = -kPullRadiusMm; x <= kPullRadiusMm; x += 2.0) m.formed_points += std::hypot(x, y) <= kPullRadiusMm;
  return m;
}

}  // namespace

TEST(Measure, SyntheticScanOfAFormedDome) {
  const Measured m = run(write_scan(fixture(), "scan"));
  const MeasureResult& r = m.result;
  std::printf("measure: %d of %d formed-area points (confidence >= 0.5), mean 3D error %.3f mm, max %.3f mm; "
              "tags %zu, homography rms %.2f px, frame rms %.3f mm, checker dE76 %.1f -> %.1f; flow %.1f s (%d matches); "
              "ARAP %d factorisation(s), %d solves, %.1f s; total %.1f s\n",
              m.formed_measured, m.formed_points, m.mean_error_mm, m.max_error_mm, r.tags_found.size(), r.homography_rms_px,
              r.frame_rms_mm, r.checker_delta_e_before, r.checker_delta_e_after, r.flow_report.seconds,
              r.flow_report.consistent_matches, r.flattening.factorisations, r.flattening.solves, r.flattening.seconds, r.seconds);
  for (const auto& w : r.warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_EQ(r.frame, "mold");
  EXPECT_EQ(r.tags_found.size(), 4u);
  EXPECT_TRUE(r.colour_corrected);
  EXPECT_LT(r.checker_delta_e_after, r.checker_delta_e_before);
  EXPECT_EQ(r.flattening.factorisations, 1);
  EXPECT_GT(m.formed_measured, 0.9 * m.formed_points);
  EXPECT_LT(m.mean_error_mm, 0.3);
  // The JSON as the issue defines it.
  const auto j = nlohmann::json::parse(measured_json(r, "mold.stl", "scan.obj", "pattern.png"));
  EXPECT_EQ(j["mold"], "mold.stl");
  ASSERT_EQ(j["points"].size(), r.points.size());
  EXPECT_EQ(j["points"][0]["flat_mm"].size(), 2u);
  EXPECT_EQ(j["points"][0]["position_mm"].size(), 3u);
  EXPECT_GE(j["points"][0]["confidence"].get<double>(), 0.0);
  EXPECT_LE(j["points"][0]["confidence"].get<double>(), 1.0);
  // Pictures of figure 5 (d)-(f), all of the flat domain's size.
  EXPECT_EQ(r.scan_flat.width, r.pattern_aligned.width);
  EXPECT_EQ(r.flow_picture.width, r.scan_flat.width);
}

TEST(Measure, CheckerHiddenContinuesUncorrectedWithAWarning) {
  const Measured m = run(write_scan(fixture(), "scan_nochecker", {true, {}}));
  EXPECT_FALSE(m.result.colour_corrected);
  ASSERT_FALSE(m.result.warnings.empty());
  bool warned = false;
  for (const auto& w : m.result.warnings) warned |= w.find("colour checker was not found") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_LT(m.mean_error_mm, 0.3);  // the flow's local normalisation copes with the cast
}

TEST(Measure, TagsNotFoundAreNamed) {
  const fs::path obj = write_scan(fixture(), "scan_notags", {false, {1, 2}});
  const tf::sim::Mesh scan = tf::sim::load_model(obj.string());
  try {
    measure_scan(scan, fixture().pattern, fixture().layout, std::nullopt);
    FAIL() << "a scan with two of four tags hidden was measured";
  } catch (const tf::sim::Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("tags 1, 2 not found"), std::string::npos) << msg;
    EXPECT_NE(msg.find("found: 0, 3"), std::string::npos) << msg;
  }
}

TEST(Measure, ScanWithoutTextureIsAnError) {
  tf::sim::Mesh scan;
  scan.source_path = "bare.obj";
  scan.V.resize(3, 3);
  scan.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  scan.F.resize(1, 3);
  scan.F << 0, 1, 2;
  try {
    measure_scan(scan, fixture().pattern, fixture().layout, std::nullopt);
    FAIL();
  } catch (const tf::sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("bare.obj: the scan has no texture"), std::string::npos) << e.what();
  }
}
