// Camera calibration from synthetic views of an AprilTag board (synthetic_camera.hpp, the
// board drawn as the "frame" with no opening): the intrinsics come back, and poor
// calibrations are refused: too few views, the board from one angle only, a board file that
// does not match the board (error too high).
#include <gtest/gtest.h>

#include <random>

#include "synthetic_camera.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/camera_calibration.hpp"
#include "tf/vision/tag_sheets.hpp"

using namespace tf;
using namespace tf::vision;

namespace {

CameraModel true_camera() {
  CameraModel c;
  c.width = 1280;
  c.height = 720;
  c.camera_matrix << 1790, 0, 643.5, 0, 1791, 357.2, 0, 0, 1;
  c.distortion << -0.12, 0.08, 0.0006, -0.0004, -0.02;
  return c;
}

struct Views {
  TagLayout board = layout_calibration_board(BoardOptions{});
  sim::Image dummy_print;
  std::vector<sim::Image> tilted, frontal;
  std::vector<std::string> tilted_names, frontal_names;
  sim::Image view(double distance, double tx, double ty, double roll, Eigen::Vector3d at, unsigned seed) {
    test::Scene s;
    s.camera = true_camera();
    test::aim_camera(s, distance, tx, ty, roll, at);
    s.print = &dummy_print;
    s.print_geometry = sim::PrintGeometry::for_sheet(1, 1, 25.4);
    s.frame = board;
    s.frame_z_mm = 0;
    s.opening = SheetRect{1e9, 1e9, -1e9, -1e9};  // no opening: the board everywhere
    s.supersample = 2;
    s.seed = seed;
    return test::render(s);
  }
  Views() {
    dummy_print.width = dummy_print.height = 2;
    dummy_print.rgb.assign(12, 255);
  }
  void render_tilted() {
    // Close enough that the board fills most of the picture, aimed at different parts of it
    // so that its corners reach the image's corners (where the distortion is largest).
    const double tilts[8][5] = {{25, 0, 5, 40, 40},     {-25, 0, -5, -40, -40}, {0, 25, 90, 40, -50}, {0, -25, 85, -40, 50},
                                {18, 18, 30, 0, 60},    {-18, 18, -30, 0, -60}, {18, -18, 60, 50, 0}, {-15, -20, 0, -50, 0}};
    for (int i = 0; i < 8; ++i) {
      tilted.push_back(view(360, tilts[i][0], tilts[i][1], tilts[i][2], {tilts[i][3], tilts[i][4], 0}, 10 + i));
      tilted_names.push_back("tilted" + std::to_string(i) + ".png");
    }
  }
  // Rendered only by the test that needs them (ctest runs each test in its own process).
  void render_frontal() {
    for (int i = 0; i < 3; ++i) {
      frontal.push_back(view(500 + 30 * i, 0, 0, 0, {-15.0 + 15 * i, 10.0 - 10 * i, 0}, 30 + i));
      frontal_names.push_back("frontal" + std::to_string(i) + ".png");
    }
  }
};

Views& views() {
  static Views v;
  return v;
}
Views& tilted_views() {
  Views& v = views();
  if (v.tilted.empty()) v.render_tilted();
  return v;
}

}  // namespace

TEST(CameraCalibration, RecoversTheIntrinsicsAndRefusesTooFewViewsOrAMismatchedBoard) {
  auto& v = tilted_views();
  const auto r = calibrate_camera(v.tilted, v.tilted_names, v.board);
  ASSERT_TRUE(r.ok) << r.error;
  const CameraModel truth = true_camera();
  std::printf("rms %.3f px, fx %.1f (%.1f), fy %.1f (%.1f), cx %.1f (%.1f), cy %.1f (%.1f), k1 %.4f (%.4f), spread %.1f deg\n", r.rms_px,
              r.camera.camera_matrix(0, 0), truth.camera_matrix(0, 0), r.camera.camera_matrix(1, 1), truth.camera_matrix(1, 1),
              r.camera.camera_matrix(0, 2), truth.camera_matrix(0, 2), r.camera.camera_matrix(1, 2), truth.camera_matrix(1, 2),
              r.camera.distortion[0], truth.distortion[0], r.angle_spread_deg);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_NEAR(r.camera.camera_matrix(0, 0) / truth.camera_matrix(0, 0), 1.0, 0.005);
  EXPECT_NEAR(r.camera.camera_matrix(0, 2), truth.camera_matrix(0, 2), 4);
  EXPECT_NEAR(r.camera.camera_matrix(1, 2), truth.camera_matrix(1, 2), 4);
  EXPECT_EQ(r.camera.width, 1280);
  EXPECT_EQ(r.camera.views, 8);
  // What matters downstream: rays. Over the whole image, the rays of the estimate and of the
  // truth for the same pixels agree within 0.75 px once the small rotation between them
  // is taken out (a principal point a pixel off with the camera turned to match explains the
  // views equally well; the pose absorbs it).
  auto ray = [](const CameraModel& c, double x, double y) {
    const Eigen::Vector2d d((x - c.camera_matrix(0, 2)) / c.camera_matrix(0, 0), (y - c.camera_matrix(1, 2)) / c.camera_matrix(1, 1));
    const Eigen::Vector2d n = test::undistort(c, d);
    return Eigen::Vector3d(n.x(), n.y(), 1).normalized();
  };
  std::vector<Eigen::Vector3d> re, rt;
  for (int y = 10; y < 720; y += 70)
    for (int x = 10; x < 1280; x += 70) re.push_back(ray(r.camera, x, y)), rt.push_back(ray(truth, x, y));
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < re.size(); ++i) H += re[i] * rt[i].transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d Rot = svd.matrixV() * svd.matrixU().transpose();
  double worst = 0;
  for (size_t i = 0; i < re.size(); ++i)
    worst = std::max(worst, std::acos(std::clamp((Rot * re[i]).dot(rt[i]), -1.0, 1.0)) * truth.camera_matrix(0, 0));
  std::printf("largest ray error over the image (after the best rotation): %.3f px\n", worst);
  EXPECT_LT(worst, 0.75);
  // camera.json round trip keeps what registration needs.
  const CameraModel back = parse_camera(camera_json(r.camera), "camera.json");
  EXPECT_DOUBLE_EQ(back.camera_matrix(0, 0), r.camera.camera_matrix(0, 0));
  EXPECT_DOUBLE_EQ(back.distortion[4], r.camera.distortion[4]);
  EXPECT_NEAR(back.reprojection_error_px, r.rms_px, 1e-12);
  // The same views, refused: only four of them; a board file that does not match the board.
  {
    std::vector<sim::Image> four(v.tilted.begin(), v.tilted.begin() + 4);
    std::vector<std::string> names(v.tilted_names.begin(), v.tilted_names.begin() + 4);
    const auto r = calibrate_camera(four, names, v.board);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("only 4 usable views"), std::string::npos) << r.error;
  }
  {
    TagLayout wrong = v.board;
    for (auto& t : wrong.tags) t.center_mm.x() *= 1.03;  // printed at 97 % across: a board file that does not match
    const auto r = calibrate_camera(v.tilted, v.tilted_names, wrong);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("reprojection error"), std::string::npos) << r.error;
  }
}

TEST(CameraCalibration, BoardFromOneAngleOnlyIsRefused) {
  auto& v = views();
  v.render_frontal();
  CalibrationOptions o;
  o.min_views = 3;
  const auto r = calibrate_camera(v.frontal, v.frontal_names, v.board, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("one angle only"), std::string::npos) << r.error;
}

TEST(CameraCalibration, ImagesOfDifferentSizesAreRefused) {
  auto& v = views();
  std::vector<sim::Image> ims(2);
  ims[0].width = 1280, ims[0].height = 720, ims[0].rgb.assign(1280 * 720 * 3, 200);
  ims[1].width = 640, ims[1].height = 360, ims[1].rgb.assign(640 * 360 * 3, 200);
  EXPECT_THROW(calibrate_camera(ims, {"a.png", "b.png"}, v.board), sim::Error);
}
