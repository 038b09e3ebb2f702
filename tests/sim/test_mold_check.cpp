// Every mold is checked before it is returned (mold.hpp): an open relief and a scan with a
// hundred holes give closed molds whose volumes are box minus model and model plus plate,
// with the model's volume computed here from its height field; a mold corrupted after its
// boolean (the fault-injection hook) is refused with what failed; check_mold itself refuses an
// open, an inside-out and a wrong-volume solid.
#include <gtest/gtest.h>

#include "tf/sim/error.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/mold_boolean.hpp"
#include "tf/sim/mold/mold_shapes.hpp"

using namespace tf::sim;

namespace {

// Volume under a height field's triangles down to z = z0 (exact for linear faces).
double volume_under(const Mesh& m, double z0) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    v += 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x()) * ((a.z() + b.z() + c.z()) / 3.0 - z0);
  }
  return v;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MoldCheck, ReliefMoldsAreClosedWithTheVolumeOfTheSolidUnderIt) {
  Mesh relief = make_relief_surface(0.15, 0.02, 30);
  relief.V.col(2).array() -= relief.V.col(2).minCoeff();  // placed: lowest point on z = 0
  // The ripples reach z = 0 inside the rim: the solid gets a 2 mm plinth under the relief.
  const double plinth = 2e-3;
  const double model = volume_under(relief, 0.0) + plinth * 0.15 * 0.15;
  MoldOptions o;
  const MoldResult neg = make_negative_mold(relief, o);
  const MoldResult pos = make_positive_mold(relief, o);
  EXPECT_TRUE(is_closed_solid(neg.mesh));
  EXPECT_TRUE(is_closed_solid(pos.mesh));
  const Bounds b = bounds(relief.V);
  const double wall = 3e-3, base = 3e-3, margin = 5e-3;
  const double box = (b.size().x() + 2 * wall) * (b.size().y() + 2 * wall) * (b.size().z() + plinth + base);
  const double plate = (b.size().x() + 2 * margin) * (b.size().y() + 2 * margin) * base;
  EXPECT_NEAR(neg.volume_m3, box - model, 1e-3 * (box - model));
  EXPECT_NEAR(pos.volume_m3, model + plate, 1e-3 * (model + plate));
  ASSERT_FALSE(neg.repairs.empty());
  EXPECT_NE(neg.repairs.front().find("skirt"), std::string::npos) << neg.repairs.front();
}

TEST(MoldCheck, ScanWithAHundredHolesGivesClosedMolds) {
  // Issue 10: such a scan gave a 52-triangle negative mold holding 0.0004 cm³.
  const Mesh scan = make_scan_with_holes(0.04, 100);
  const MoldResult neg = make_negative_mold(scan);
  const MoldResult pos = make_positive_mold(scan);
  EXPECT_TRUE(is_closed_solid(neg.mesh));
  EXPECT_TRUE(is_closed_solid(pos.mesh));
  const double dome = enclosed_volume(make_hemisphere_mold(0.04, 96, 32));
  const double box = (0.08 + 6e-3) * (0.08 + 6e-3) * (0.04 + 3e-3);
  EXPECT_NEAR(neg.volume_m3, box - dome, 3e-3 * (box - dome));
  EXPECT_NEAR(pos.volume_m3, dome + 0.09 * 0.09 * 3e-3, 3e-3 * dome);
}

TEST(MoldCheck, AMoldCorruptedAfterItsBooleanIsRefused) {
  const Mesh dome = make_hemisphere_mold(0.03, 32, 8);
  const auto refused = [&](const std::function<void(Mesh&)>& fault, bool positive) {
    MoldOptions o;
    o.tamper_before_check = fault;
    return error_of([&] { positive ? (void)make_positive_mold(dome, o) : (void)make_negative_mold(dome, o); });
  };
  // An open mold (a face lost), as the relief mold with 70 open edges.
  const auto drop_face = [](Mesh& m) { m.F.conservativeResize(m.F.rows() - 1, 3); };
  for (bool positive : {false, true}) {
    const std::string e = refused(drop_face, positive);
    EXPECT_NE(e.find(positive ? "the positive mold failed its check" : "the negative mold failed its check"),
              std::string::npos) << e;
    EXPECT_NE(e.find("open: 3 border edges"), std::string::npos) << e;
    EXPECT_NE(e.find("not written"), std::string::npos) << e;
  }
  // Inside out (the positive mold with a negative volume).
  const std::string inside_out = refused([](Mesh& m) { m.F.col(1).swap(m.F.col(2)); }, true);
  EXPECT_NE(inside_out.find("inside out"), std::string::npos) << inside_out;
  // Closed and outward but not the volume it should be (a boolean that lost the cavity).
  const std::string wrong = refused([](Mesh& m) { m.V *= 1.01; }, false);
  EXPECT_NE(wrong.find("were expected"), std::string::npos) << wrong;
  // And untouched it passes.
  EXPECT_EQ(refused([](Mesh&) {}, false), "");
}

TEST(MoldCheck, CheckMoldAcceptsOnlyAClosedOutwardSolidOfTheExpectedVolume) {
  const Mesh box = make_box({0, 0, 0}, {0.01, 0.02, 0.03});
  const double v = 0.01 * 0.02 * 0.03;
  EXPECT_NO_THROW(check_mold(box, v, "test", "box"));
  EXPECT_NO_THROW(check_mold(box, v * (1 + 0.9e-3), "test", "box"));
  EXPECT_THROW(check_mold(box, v * (1 + 1.1e-3), "test", "box"), Error);
  Mesh two = concatenate({box, make_box({0.005, 0.005, 0.005}, {0.02, 0.03, 0.04})});
  EXPECT_NE(error_of([&] { check_mold(two, enclosed_volume(two), "test", "two"); }).find("self-intersecting"),
            std::string::npos);
  Mesh empty;
  EXPECT_NE(error_of([&] { check_mold(empty, v, "test", "empty"); }).find("no faces"), std::string::npos);
}
