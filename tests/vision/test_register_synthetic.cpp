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
    print.width = g.width_px;
    print.height = g.height_px;
    print.rgb.assign(static_cast<size_t>(g.width_px) * g.height_px * 3, 255);
    // A texture in the forming area: 4 mm checker with colour, so the detector has clutter.
    TagLayoutOptions to;
    to.clamp_overlap_mm = kOverlap;
    const SheetRect fa = forming_area(kSheetW, kSheetL, to);
    for (int r = 0; r < g.height_px; ++r)
      for (int c = 0; c < g.width_px; ++c) {
        const Eigen::Vector2d p = g.pixel_centre_mm(c, r);
        if (!fa.contains(p)) continue;
        const bool k = (static_cast<int>(std::floor(p.x() / 4)) + static_cast<int>(std::floor(p.y() / 4))) & 1;
        std::uint8_t* px = &print.rgb[(static_cast<size_t>(r) * g.width_px + c) * 3];
        px[0] = k ? 200 : 40, px[1] = k ? 60 : 160, px[2] = k ? 30 : 90;
      }
    sheet.tags = layout_registration_tags(kSheetW, kSheetL, to);
    sheet.source = "registration.json";
    draw_registration_tags(print, g, sheet.tags);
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
