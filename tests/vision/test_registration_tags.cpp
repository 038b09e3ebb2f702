// Registration tags: the layout keeps every tag between the clamp frame's inner edge and the
// forming area, and the AprilTag library's own detector finds each drawn tag, with its id,
// at the centre registration.json states, within one print pixel.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tf/sim/error.hpp"
#include "tf/vision/registration_tags.hpp"

using namespace tf;

TEST(RegistrationTags, LayoutSitsBetweenClampFrameAndFormingArea) {
  vision::TagLayoutOptions o;
  const auto tags = vision::layout_registration_tags(240, 260, o);
  ASSERT_GE(tags.size(), 8u);
  const auto vis = vision::visible_area(240, 260, o);
  const auto form = vision::forming_area(240, 260, o);
  EXPECT_NEAR(vis.x0, -110, 1e-12);
  EXPECT_NEAR(vis.y1, 120, 1e-12);
  const double half_total = 0.5 * o.size_mm * 10 / 8;  // white border module included
  for (size_t i = 0; i < tags.size(); ++i) {
    const auto& t = tags[i];
    EXPECT_EQ(t.id, static_cast<int>(i));
    EXPECT_LT(t.id, vision::kFirstMachineTagId);
    EXPECT_DOUBLE_EQ(t.size_mm, 10.0);
    // Fully visible inside the clamp frame, fully outside the forming area.
    EXPECT_GE(t.center_mm.x() - half_total, vis.x0 - 1e-9);
    EXPECT_LE(t.center_mm.x() + half_total, vis.x1 + 1e-9);
    EXPECT_GE(t.center_mm.y() - half_total, vis.y0 - 1e-9);
    EXPECT_LE(t.center_mm.y() + half_total, vis.y1 + 1e-9);
    const bool outside = t.center_mm.x() + half_total <= form.x0 || t.center_mm.x() - half_total >= form.x1 ||
                         t.center_mm.y() + half_total <= form.y0 || t.center_mm.y() - half_total >= form.y1;
    EXPECT_TRUE(outside) << "tag " << t.id;
    for (size_t k = 0; k < i; ++k)
      EXPECT_GT((tags[k].center_mm - t.center_mm).cwiseAbs().maxCoeff(), 2 * half_total) << t.id << " overlaps " << k;
  }
}

TEST(RegistrationTags, TooSmallSheetIsRefused) {
  EXPECT_THROW(vision::layout_registration_tags(40, 40, vision::TagLayoutOptions{}), sim::Error);
}

TEST(RegistrationTags, DetectorFindsEveryTagAtItsStatedCentre) {
  const double dpi = 200;
  const auto g = sim::PrintGeometry::for_sheet(240, 260, dpi);
  sim::Image print;
  print.width = g.width_px;
  print.height = g.height_px;
  print.rgb.assign(static_cast<size_t>(g.width_px) * g.height_px * 3, 255);
  const auto tags = vision::layout_registration_tags(240, 260, vision::TagLayoutOptions{});
  vision::draw_registration_tags(print, g, tags);
  // Through the JSON and back: the positions the camera registration will read.
  const auto stated = vision::parse_registration_json(vision::registration_json(tags, 240, 260, false), "registration.json");
  ASSERT_EQ(stated.size(), tags.size());

  image_u8_t* im = image_u8_create(g.width_px, g.height_px);
  for (int y = 0; y < g.height_px; ++y)
    for (int x = 0; x < g.width_px; ++x) im->buf[y * im->stride + x] = print.rgb[(static_cast<size_t>(y) * g.width_px + x) * 3];
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = 1.0;
  td->nthreads = 2;
  zarray_t* dets = apriltag_detector_detect(td, im);
  std::map<int, Eigen::Vector2d> found;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d;
    zarray_get(dets, i, &d);
    found[d->id] = Eigen::Vector2d(d->c[0], d->c[1]);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
  image_u8_destroy(im);

  EXPECT_EQ(found.size(), stated.size());
  for (const auto& t : stated) {
    ASSERT_TRUE(found.count(t.id)) << "tag " << t.id << " not detected";
    // apriltag's pixel coordinates put pixel centres at +0.5, as PrintGeometry does.
    const Eigen::Vector2d want = g.pixel_of_mm(t.center_mm);
    EXPECT_LT((found[t.id] - want).norm(), 1.0) << "tag " << t.id << " found at " << found[t.id].transpose()
                                                << " stated " << want.transpose();
  }
}

TEST(RegistrationTags, JsonSchemaAndErrors) {
  const std::string j = vision::registration_json({{3, {1.5, -2.0}, 10.0}}, 240, 260, true);
  EXPECT_NE(j.find("\"family\": \"tag36h11\""), std::string::npos);
  EXPECT_NE(j.find("\"mirrored_print\": true"), std::string::npos);
  const auto t = vision::parse_registration_json(j, "r.json");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].id, 3);
  EXPECT_DOUBLE_EQ(t[0].center_mm.y(), -2.0);
  EXPECT_THROW(vision::parse_registration_json("{", "r.json"), sim::Error);
  EXPECT_THROW(vision::parse_registration_json(R"({"family":"tag16h5","tags":[]})", "r.json"), sim::Error);
  try {
    vision::parse_registration_json(R"({"family":"tag36h11","tags":[{"id":1,"center_mm":[1],"size_mm":10}]})", "r.json");
    FAIL();
  } catch (const sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("tags[0]"), std::string::npos) << e.what();
  }
}
