// Sheet registration on synthetic camera images (synthetic_camera.hpp): a print made here
// from the registration tags and a texture, a frame 5 mm above the sheet, a tilted camera with
// lens distortion, blur, noise and uneven light. Ground truth is known, so every number can
// be checked. (The 95th-percentile accuracy on prepare's own print.png is in
// tests/host/test_cmd_register.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "synthetic_camera.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"
#include "tf/vision/tag_sheets.hpp"

using namespace tf;
using namespace tf::vision;

namespace {

constexpr double kSheetW = 200, kSheetL = 140, kOverlap = 10, kFrameZ = 5;

struct Fixture {
  sim::Image print;
  sim::PrintGeometry g;
  TagLayout sheet, frame;
  FrameTemplateOptions fo;
  Fixture() {
    g = sim::PrintGeometry::for_sheet(kSheetW, kSheetL, 300);
    print = test::synthetic_print(kSheetW, kSheetL, kOverlap, 300, 4, sheet);
    fo.sheet_width_mm = kSheetW;
    fo.sheet_length_mm = kSheetL;
    fo.clamp_overlap_mm = kOverlap;
    fo.z_mm = kFrameZ;
    frame = layout_frame_tags(fo);
    frame.source = "frame.json";
  }
  test::Scene scene(const test::SceneOffset& off, unsigned seed) const {
    test::Scene s;
    s.camera = test::hd_camera();
    test::aim_camera(s, 420, 3, 12, 2);
    s.print = &print;
    s.print_geometry = g;
    s.frame = frame;
    s.frame_z_mm = kFrameZ;
    s.opening = frame_opening(fo);
    s.offset = off;
    s.seed = seed;
    return s;
  }
};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

const Fixture& fixture() {
  static Fixture f;
  return f;
}

}  // namespace

TEST(RegisterSynthetic, FrameTagsAreAllInViewAndAboveTheSheet) {
  const auto& f = fixture();
  const auto s = f.scene({}, 1);
  for (const auto& t : f.frame.tags) {
    EXPECT_GE(t.id, kFirstMachineTagId);
    EXPECT_DOUBLE_EQ(t.z_mm, kFrameZ);
    for (const auto& c : tag_corners_mm(t)) {
      const Eigen::Vector2d px = test::project(s, {c.x(), c.y(), t.z_mm});
      EXPECT_TRUE(px.x() > 5 && px.y() > 5 && px.x() < 1915 && px.y() < 1075) << "frame tag " << t.id << " out of view";
    }
  }
}

TEST(RegisterSynthetic, OffsetMatchesGroundTruth) {
  const auto& f = fixture();
  const test::SceneOffset truth{1.3, -0.8, 0.4};
  const auto s = f.scene(truth, 7);
  const sim::Image im = test::render(s);
  const auto r = register_sheet(im, s.camera, f.frame, f.sheet);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NEAR(r.dx_mm, truth.dx_mm, 0.1);
  EXPECT_NEAR(r.dy_mm, truth.dy_mm, 0.1);
  EXPECT_NEAR(r.rotation_deg, truth.rotation_deg, 0.05);
  EXPECT_EQ(r.sheet_tags_used.size(), f.sheet.tags.size());
  EXPECT_EQ(r.frame_tags_used.size(), f.frame.tags.size());
  std::printf("dx %.4f (%.4f) dy %.4f (%.4f) rot %.4f (%.4f) sigma %.4f %.4f %.4f rms %.4f frame %.3f px detect %.1f ms est %.1f ms\n",
              r.dx_mm, truth.dx_mm, r.dy_mm, truth.dy_mm, r.rotation_deg, truth.rotation_deg, r.sigma_dx_mm, r.sigma_dy_mm,
              r.sigma_rotation_deg, r.rms_sheet_residual_mm, r.frame_reprojection_px, r.detect_ms, r.estimate_ms);
  EXPECT_EQ(r.correction_text(), "move the sheet 1.3 mm left and 0.8 mm away from you, then turn it 0.40 deg clockwise");
}

TEST(RegisterSynthetic, OccludedTagsAreNamedAndIgnoringTagHeightsMissesByTenths) {
  const auto& f = fixture();
  const test::SceneOffset truth{-0.6, 1.1, -0.25};
  auto s = f.scene(truth, 11);
  const int hidden_frame = f.frame.tags[2].id;
  s.occluded_tags = {hidden_frame};
  sim::Image im = test::render(s);
  const RegistrationTag& hidden_sheet = f.sheet.tags[5];
  test::occlude_at(im, s, truth.apply(hidden_sheet.center_mm), 0.9 * hidden_sheet.size_mm);
  const auto r = register_sheet(im, s.camera, f.frame, f.sheet);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.sheet_tags_missing, std::vector<int>{hidden_sheet.id});
  EXPECT_EQ(r.frame_tags_missing, std::vector<int>{hidden_frame});
  const std::string all = joined(r.warnings);
  EXPECT_NE(all.find("sheet tags not seen (occluded, covered or out of view): " + std::to_string(hidden_sheet.id)), std::string::npos) << all;
  EXPECT_NE(all.find("frame tags not seen (occluded, dirty or out of view): " + std::to_string(hidden_frame)), std::string::npos) << all;
  EXPECT_NEAR(r.dx_mm, truth.dx_mm, 0.05);
  EXPECT_NEAR(r.dy_mm, truth.dy_mm, 0.05);
  EXPECT_NEAR(r.rotation_deg, truth.rotation_deg, 0.03);
  // The same image with the frame tags taken to lie in the sheet plane: the camera looks
  // 12 degrees from the side, so 5 mm of height shifts the sheet by about 5 tan(12 deg) = 1 mm.
  RegistrationOptions flat;
  flat.use_tag_heights = false;
  const auto w = register_sheet(im, s.camera, f.frame, f.sheet, flat);
  ASSERT_TRUE(w.ok) << w.error;
  const double miss = std::hypot(w.dx_mm - truth.dx_mm, w.dy_mm - truth.dy_mm);
  std::printf("with heights: %.4f mm off; ignoring them: %.3f mm off\n", std::hypot(r.dx_mm - truth.dx_mm, r.dy_mm - truth.dy_mm), miss);
  EXPECT_GT(miss, 0.3);
}

TEST(RegisterSynthetic, CornersAreRefinedBelowATenthOfAPixel) {
  // Against the true projection of every tag corner: the edge fit must beat AprilTag's own
  // corners (refine_edges), which is what the offset's accuracy rests on. Frame tags are
  // rendered exactly; the sheet's tags are print pixels (300 DPI: 0.085 mm, half a camera
  // pixel), whose edges sit up to half a print pixel from registration.json's, so they are
  // reported but held to a looser bound.
  const auto& f = fixture();
  const test::SceneOffset truth{0.4, 0.2, 0.1};
  const auto s = f.scene(truth, 5);
  const sim::Image im = test::render(s);
  auto rms_against_truth = [&](bool subpixel, bool frame_tags) {
    DetectionOptions o;
    o.subpixel = subpixel;
    double ss = 0;
    int n = 0;
    for (const auto& d : TagDetector(o).detect(im)) {
      const RegistrationTag* t = frame_tags ? f.frame.find(d.id) : f.sheet.find(d.id);
      if (!t) continue;
      const auto c = tag_corners_mm(*t);
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d p = frame_tags ? c[k] : truth.apply(c[k]);
        const Eigen::Vector2d px = test::project(s, {p.x(), p.y(), t->z_mm});
        ss += (px - d.corners_px[k]).squaredNorm();
        ++n;
      }
    }
    return std::sqrt(ss / n);
  };
  const double frame_fit = rms_against_truth(true, true), frame_april = rms_against_truth(false, true);
  const double sheet_fit = rms_against_truth(true, false), sheet_april = rms_against_truth(false, false);
  std::printf("corner error rms (px): frame tags: edge fit %.4f, AprilTag alone %.4f; sheet tags: edge fit %.4f, AprilTag alone %.4f\n",
              frame_fit, frame_april, sheet_fit, sheet_april);
  EXPECT_LT(frame_fit, 0.1);
  EXPECT_LT(frame_fit, 0.5 * frame_april);
  EXPECT_LT(sheet_fit, 0.3);
  EXPECT_LT(sheet_fit, sheet_april);
}

TEST(RegisterSynthetic, MirroredSheetIsRecognised) {
  const auto& f = fixture();
  auto s = f.scene({0.5, 0.5, 0}, 3);
  s.sheet_face_down = true;
  const auto r = register_sheet(test::render(s), s.camera, f.frame, f.sheet);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.placement, SheetPlacement::mirrored);
  EXPECT_NE(r.error.find("mirror-image"), std::string::npos) << r.error;
  EXPECT_NE(offset_json(r).find("\"placement\": \"mirrored\""), std::string::npos);
}

TEST(RegisterSynthetic, SheetTurnedAroundIsRecognised) {
  const auto& f = fixture();
  const auto s = f.scene({0.3, -0.2, 180.2}, 4);
  const auto r = register_sheet(test::render(s), s.camera, f.frame, f.sheet);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.placement, SheetPlacement::turned_around);
  EXPECT_NEAR(std::remainder(r.rotation_deg - 180.2, 360.0), 0, 0.05);
  EXPECT_NE(r.error.find("turned around"), std::string::npos) << r.error;
}

TEST(RegisterSynthetic, CameraOfAnotherResolutionIsRefused) {
  const auto& f = fixture();
  CameraModel other = test::hd_camera();
  other.width = 1280;
  other.height = 720;
  other.source = "camera-720p.json";
  sim::Image im;
  im.width = 1920;
  im.height = 1080;
  im.rgb.assign(1920 * 1080 * 3, 128);
  im.source_path = "frame.png";
  try {
    register_sheet(im, other, f.frame, f.sheet);
    FAIL() << "a 1280 x 720 calibration was used on a 1920 x 1080 image";
  } catch (const sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("camera-720p.json is for 1280 x 720 images, frame.png is 1920 x 1080"), std::string::npos) << e.what();
  }
}

TEST(RegisterSynthetic, NoTagsAtAllSaysWhatToCheck) {
  const auto& f = fixture();
  sim::Image im;
  im.width = 1920;
  im.height = 1080;
  im.rgb.assign(1920 * 1080 * 3, 200);
  const auto r = register_sheet(im, test::hd_camera(), f.frame, f.sheet);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("frame tags seen"), std::string::npos) << r.error;
  EXPECT_EQ(r.frame_tags_missing.size(), f.frame.tags.size());
}

TEST(RegisterSynthetic, LayoutFilesShareOneSchemaAndRejectBadInput) {
  const auto& f = fixture();
  const TagLayout back = parse_tag_layout(tag_layout_json(f.frame), "frame.json");
  ASSERT_EQ(back.tags.size(), f.frame.tags.size());
  EXPECT_DOUBLE_EQ(back.tags[3].z_mm, kFrameZ);
  EXPECT_EQ(back.tags[3].center_mm, f.frame.tags[3].center_mm);
  // prepare's registration.json reads with the same parser, z_mm 0.
  const TagLayout sheet = parse_tag_layout(registration_json(f.sheet.tags, kSheetW, kSheetL, false), "registration.json");
  EXPECT_DOUBLE_EQ(sheet.tags[0].z_mm, 0.0);
  EXPECT_THROW(parse_tag_layout(R"({"family":"tag36h11","tags":[{"id":1,"center_mm":[0,0],"size_mm":10},{"id":1,"center_mm":[5,0],"size_mm":10}]})", "dup.json"), sim::Error);
  EXPECT_THROW(parse_tag_layout(R"({"family":"tag25h9","tags":[]})", "fam.json"), sim::Error);
  EXPECT_THROW(parse_tag_layout(R"({"family":"tag36h11","tags":[{"id":1,"center_mm":[0,0],"size_mm":10,"z_mm":"high"}]})", "z.json"), sim::Error);
  const CameraModel c = parse_camera(camera_json(test::hd_camera()), "camera.json");
  EXPECT_EQ(c.width, 1920);
  EXPECT_DOUBLE_EQ(c.distortion[0], -0.11);
  EXPECT_THROW(parse_camera(R"({"camera_matrix":[1,0,0,0,1,0,0,0,1],"image_size":[10,10]})", "c.json"), sim::Error);
}
