// Negative and positive molds, vents and repair (sim/include/tf/sim/mold/mold.hpp). Every check is
// against an independent computation: a brute-force point-to-triangle distance for the cavity,
// analytic box / plate / vent volumes, an edge-pairing watertightness count beside CGAL's.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <cmath>
#include <map>
#include <numbers>
#include <random>

#include "tf/sim/error.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mold/mold_boolean.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mold/mold_shapes.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/placement.hpp"

using namespace tf::sim;

namespace {

constexpr double mm = 1e-3;

// Closest distance from p to triangle abc (Ericson, Real-Time Collision Detection 5.1.5).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * vb * denom + ac * vc * denom)).norm();
}

double distance_to_mesh(const Eigen::Vector3d& p, const Mesh& m) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    best = std::min(best, point_triangle_distance(p, m.V.row(m.F(f, 0)), m.V.row(m.F(f, 1)), m.V.row(m.F(f, 2))));
  }
  return best;
}

// Every directed edge has exactly one reverse partner: closed and consistently oriented.
bool edges_pair_up(const Mesh& m) {
  std::map<std::pair<int, int>, int> count;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) ++count[{m.F(f, k), m.F(f, (k + 1) % 3)}];
  }
  for (const auto& [e, n] : count) {
    if (n != 1) return false;
    auto it = count.find({e.second, e.first});
    if (it == count.end() || it->second != 1) return false;
  }
  return true;
}

Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

// A small bumpy dome: curved, not axisymmetric, flat base on z = 0.
Mesh test_dome() {
  Mesh m = make_bumpy_dome(20 * mm, 0.08, 10, 28);
  m.source_path = "dome.stl";
  return m;
}

// Cylinder of radius R, height H with a cylindrical pit of radius r and depth d on top.
Mesh cup(double R, double H, double r, double d, int segments) {
  return make_revolved({{0, 0}, {R, 0}, {R, H}, {r, H}, {r, H - d}, {0, H - d}}, segments);
}

}  // namespace

TEST(MoldShapes, VolumesOfBuiltSolidsMatchFormulas) {
  EXPECT_NEAR(enclosed_volume(make_box({0, 0, 0}, {1, 2, 3})), 6.0, 1e-12);
  // Equal-area 24-gon prism: exactly π r² h.
  EXPECT_NEAR(enclosed_volume(make_cylinder(0.3, -0.2, 0.5, 1.0, 3.0, 24, true)), std::numbers::pi * 0.25 * 2.0, 1e-12);
  EXPECT_NEAR(enclosed_volume(make_pyramid_mold(2.0, 3.0)), 4.0, 1e-12);
  EXPECT_TRUE(edges_pair_up(make_uv_sphere({0, 0, 0}, 1.0, 8, 12)));
  EXPECT_TRUE(edges_pair_up(test_dome()));
}

TEST(NegativeMold, ClosedWithTheModelsCavityAndBoxMinusModelVolume) {
  const Mesh model = test_dome();
  MoldOptions o;
  o.wall_thickness_mm = 3.0;
  o.base_thickness_mm = 4.0;
  const MoldResult r = make_negative_mold(model, o);
  EXPECT_TRUE(r.repairs.empty());
  ASSERT_GT(r.mesh.num_faces(), model.num_faces());
  EXPECT_TRUE(edges_pair_up(r.mesh));
  EXPECT_TRUE(is_closed_solid(r.mesh));

  const Bounds b = bounds(model.V);
  const double box = (b.size().x() + 6 * mm) * (b.size().y() + 6 * mm) * (b.max.z() + 4 * mm);
  const double expected = box - enclosed_volume(model);
  EXPECT_NEAR(r.volume_m3, expected, 1e-3 * expected);
  EXPECT_NEAR(enclosed_volume(r.mesh), expected, 1e-3 * expected);

  // Printed opening up: the box spans z in [0, height + base], the model's apex (its highest
  // point) maps to the cavity's bottom, base thickness above the print bed.
  const Bounds mb = bounds(r.mesh.V);
  EXPECT_NEAR(mb.min.z(), 0.0, 1e-9);
  EXPECT_NEAR(mb.max.z(), b.max.z() + 4 * mm, 1e-9);
  EXPECT_NEAR(apply(r.model_to_mold, Eigen::Vector3d(0, 0, b.max.z())).z(), 4 * mm, 1e-9);

  // Points sampled on the model's surface (not its base, which is the pour opening) lie on
  // the mold's surface once moved into the mold's frame.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0;
  int samples = 0;
  for (Eigen::Index f = 0; f < model.F.rows(); f += 3) {
    const Eigen::Vector3d a = model.V.row(model.F(f, 0)), bb = model.V.row(model.F(f, 1)), c = model.V.row(model.F(f, 2));
    if (std::max({a.z(), bb.z(), c.z()}) < 1e-9) continue;  // base
    double s = u(rng), t = u(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    const Eigen::Vector3d p = a + s * (bb - a) + t * (c - a);
    worst = std::max(worst, distance_to_mesh(apply(r.model_to_mold, p), r.mesh));
    ++samples;
  }
  EXPECT_GT(samples, 100);
  EXPECT_LT(worst, 0.05 * mm);

  // And the other way: the mold's vertices are on the box or on the model.
  const Eigen::Matrix4d back = r.model_to_mold.inverse();
  double worst_back = 0;
  for (Eigen::Index i = 0; i < r.mesh.V.rows(); ++i) {
    const Eigen::Vector3d p = apply(back, r.mesh.V.row(i).transpose());
    const bool on_box = std::abs(p.x() - (b.min.x() - 3 * mm)) < 1e-9 || std::abs(p.x() - (b.max.x() + 3 * mm)) < 1e-9 ||
                        std::abs(p.y() - (b.min.y() - 3 * mm)) < 1e-9 || std::abs(p.y() - (b.max.y() + 3 * mm)) < 1e-9 ||
                        std::abs(p.z()) < 1e-9 || std::abs(p.z() - (b.max.z() + 4 * mm)) < 1e-9;
    if (!on_box) worst_back = std::max(worst_back, distance_to_mesh(p, model));
  }
  EXPECT_LT(worst_back, 0.05 * mm);
}

TEST(NegativeMold, CavityOpensAtTheBase) {
  // The pyramid's base square becomes a square hole in the box's floor: the mold's area at the
  // pour side equals the box's face minus the base.
  const Mesh model = make_pyramid_mold(20 * mm, 15 * mm);
  MoldOptions o;
  o.flip_negative_for_printing = false;
  const MoldResult r = make_negative_mold(model, o);
  double floor_area = 0;
  for (Eigen::Index f = 0; f < r.mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = r.mesh.V.row(r.mesh.F(f, 0)), b = r.mesh.V.row(r.mesh.F(f, 1)), c = r.mesh.V.row(r.mesh.F(f, 2));
    if (std::abs(a.z()) + std::abs(b.z()) + std::abs(c.z()) < 1e-12) floor_area += 0.5 * (b - a).cross(c - a).norm();
  }
  const double side = 26 * mm;
  EXPECT_NEAR(floor_area, side * side - 20 * mm * 20 * mm, 1e-12);
  const double expected = side * side * 18 * mm - 20 * mm * 20 * mm * 15 * mm / 3;
  EXPECT_NEAR(r.volume_m3, expected, 1e-3 * expected);
}

TEST(PositiveMold, ClosedWithVolumeModelPlusPlate) {
  const Mesh model = test_dome();
  MoldOptions o;
  o.base_thickness_mm = 3.0;
  o.margin_mm = 5.0;
  const MoldResult r = make_positive_mold(model, o);
  EXPECT_TRUE(edges_pair_up(r.mesh));
  EXPECT_TRUE(is_closed_solid(r.mesh));
  const Bounds b = bounds(model.V);
  const double plate = (b.size().x() + 10 * mm) * (b.size().y() + 10 * mm) * 3 * mm;
  const double expected = enclosed_volume(model) + plate;
  EXPECT_NEAR(r.volume_m3, expected, 1e-3 * expected);
  EXPECT_NEAR(bounds(r.mesh.V).min.z(), 0.0, 1e-12);
  EXPECT_NEAR(bounds(r.mesh.V).max.z(), b.max.z() + 3 * mm, 1e-9);
  EXPECT_TRUE(r.vents.empty());
}

TEST(PositiveMold, VentDrilledFromThePitFloorRemovesPiR2L) {
  const double R = 15 * mm, H = 20 * mm, r = 6 * mm, d = 8 * mm;
  const Mesh model = cup(R, H, r, d, 48);
  MoldOptions o;
  o.base_thickness_mm = 3.0;
  const double plain = make_positive_mold(model, o).volume_m3;
  o.vent_holes = true;
  o.vent_diameter_mm = 1.5;
  const MoldResult vented = make_positive_mold(model, o);
  ASSERT_EQ(vented.vents.size(), 1u);
  const VentHole& v = vented.vents[0];
  EXPECT_NEAR(v.low_point.z(), H - d, 1e-6);
  EXPECT_LT(v.low_point.head<2>().norm(), r - 1.5 * mm);  // inside the pit floor, clear of its wall
  EXPECT_NEAR(v.pit_depth, d, 1e-6);
  const double L = (H - d) + 3 * mm;
  EXPECT_NEAR(v.length, L, 1e-6);
  const double removed = std::numbers::pi * 0.75 * mm * 0.75 * mm * L;
  EXPECT_NEAR(plain - vented.volume_m3, removed, 0.01 * removed);
  EXPECT_TRUE(edges_pair_up(vented.mesh));
}

TEST(PositiveMold, NoVentsWithoutPits) {
  MoldOptions o;
  o.vent_holes = true;
  EXPECT_TRUE(make_positive_mold(make_pyramid_mold(20 * mm, 10 * mm), o).vents.empty());
  // A pit shallower than the threshold gets none either.
  o.vent_min_depth_mm = 3.0;
  EXPECT_TRUE(make_positive_mold(cup(15 * mm, 20 * mm, 6 * mm, 2 * mm, 32), o).vents.empty());
}

TEST(MoldRepair, BoxWithAMissingFaceIsFilledOrRefused) {
  Mesh open = make_box({0, 0, 0}, {10 * mm, 10 * mm, 10 * mm});
  Mesh cut;
  cut.V = open.V;
  cut.F = open.F.bottomRows(10);  // drop the two floor triangles... keep the top: drop rows 0,1
  cut.source_path = "open_box.stl";
  // rows 0 and 1 are the floor: the hole is the base, 4 border edges.
  const MoldResult r = make_negative_mold(cut, MoldOptions{});
  ASSERT_FALSE(r.repairs.empty());
  // An open floor at the base plane is a rim: closed by a flat bottom (close_surface.hpp).
  EXPECT_NE(r.repairs.back().find("closed its rim (4 edges"), std::string::npos) << r.repairs.back();
  const double expected = 16 * mm * 16 * mm * 13 * mm - 1000 * mm * mm * mm;
  EXPECT_NEAR(r.volume_m3, expected, 1e-3 * expected);

  MoldOptions strict;
  strict.repair = false;
  try {
    make_negative_mold(cut, strict);
    FAIL() << "an open model was accepted with repair off";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("open_box.stl"), std::string::npos) << msg;
    EXPECT_NE(msg.find("not closed"), std::string::npos) << msg;
  }
}

TEST(MoldRepair, LargeHoleIsRefusedWithItsSize) {
  // A scan with gaps of 8 border edges each, more than we allow to be filled here. (A dome
  // without its base is not a hole but a rim: close_surface.hpp closes it with a flat bottom.)
  Mesh open = make_scan_with_holes(20 * mm, 10);
  open.source_path = "shell.obj";
  MoldOptions o;
  o.max_hole_edges = 5;
  try {
    make_negative_mold(open, o);
    FAIL() << "a large hole was filled";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("shell.obj"), std::string::npos) << msg;
    EXPECT_NE(msg.find("a hole with 8 border edges"), std::string::npos) << msg;
  }
  // The dome without its base: 28 rim edges closed flat, the volume of the closed dome.
  Mesh dome = test_dome();
  Mesh shell;
  shell.V = dome.V;
  shell.F = dome.F.bottomRows(dome.F.rows() - 28);
  const MoldResult r = make_positive_mold(shell, MoldOptions{});
  EXPECT_NE(r.repairs.front().find("closed its rim (28 edges"), std::string::npos) << r.repairs.front();
  EXPECT_NEAR(r.volume_m3, make_positive_mold(dome, MoldOptions{}).volume_m3, 1e-9);
}

TEST(MoldRepair, SelfIntersectingInputIsRepairedIntoTheUnionOrRefused) {
  // Two overlapping boxes in one mesh: the surface crosses itself.
  Mesh two = concatenate({make_box({0, 0, 0}, {10 * mm, 10 * mm, 10 * mm}),
                          make_box({5 * mm, 5 * mm, 0}, {15 * mm, 15 * mm, 6 * mm})});
  two.source_path = "two_boxes.obj";
  const SolidDefects d = diagnose_solid(two);
  EXPECT_TRUE(d.self_intersecting);
  EXPECT_TRUE(d.closed);

  MoldOptions strict;
  strict.repair = false;
  try {
    make_positive_mold(two, strict);
    FAIL() << "a self-intersecting model was accepted with repair off";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intersects itself"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("two_boxes.obj"), std::string::npos) << e.what();
  }

  std::vector<std::string> repairs;
  try {
    const Mesh fixed = prepare_solid(two, "two_boxes.obj", SolidRepairOptions{}, repairs);
    // Repaired: the union of the two boxes.
    const double expected = 1000 * mm * mm * mm + 600 * mm * mm * mm - 25 * 6 * mm * mm * mm;
    EXPECT_NEAR(enclosed_volume(fixed), expected, 1e-3 * expected);
    EXPECT_TRUE(is_closed_solid(fixed));
    ASSERT_FALSE(repairs.empty());
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intersects itself"), std::string::npos) << e.what();
  }
}

TEST(MoldInput, BadPlacementAndOptionsAreRefusedClearly) {
  Mesh below = make_box({0, 0, -2 * mm}, {10 * mm, 10 * mm, 10 * mm});
  below.source_path = "sunk.stl";
  try {
    make_negative_mold(below);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("below the platform"), std::string::npos) << e.what();
  }
  // A sphere touches the platform in no face: no pour opening unless it is cut flat.
  MoldOptions no_cut;
  no_cut.base_cut_mm = 0;
  try {
    make_negative_mold(make_uv_sphere({0, 0, 10 * mm}, 10 * mm, 8, 12), no_cut);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("flat"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--cut-base-mm"), std::string::npos) << e.what();
  }
  MoldOptions o;
  o.wall_thickness_mm = 0;
  try {
    make_negative_mold(make_pyramid_mold(10 * mm, 5 * mm), o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--wall-mm"), std::string::npos) << e.what();
  }
  // Floating models are moved down and say so.
  const MoldResult r = make_positive_mold(make_box({0, 0, 1 * mm}, {10 * mm, 10 * mm, 5 * mm}));
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("moved down"), std::string::npos);
}

TEST(NegativeMold, ModelWithoutAFlatBaseIsCutFlatAndTheCavityStillFits) {
  // A sphere on the platform: cut 2 % of its height (0.4 mm) above its lowest point.
  const double R = 10 * mm;
  const Mesh sphere = make_uv_sphere({0, 0, R}, R, 16, 24);
  const MoldResult r = make_negative_mold(sphere);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("cut the model flat 0.50 mm"), std::string::npos) << r.warnings.front();
  EXPECT_TRUE(edges_pair_up(r.mesh));
  EXPECT_TRUE(is_closed_solid(r.mesh));
  // model_to_mold includes the lowering: sphere points above the cut land on the mold surface.
  double worst = 0;
  for (Eigen::Index i = 0; i < sphere.V.rows(); ++i) {
    const Eigen::Vector3d p = sphere.V.row(i);
    if (p.z() < 1 * mm) continue;
    worst = std::max(worst, distance_to_mesh(apply(r.model_to_mold, p), r.mesh));
  }
  EXPECT_LT(worst, 0.05 * mm);
  // The mold's height: the sphere's height minus the cut, plus the base.
  EXPECT_NEAR(bounds(r.mesh.V).max.z(), 2 * R - 0.5 * mm + 3 * mm, 1e-9);
}

namespace {

// A body with a pointed bottom (no flat base: the mold cuts it flat) and a flat top, and a
// sphere standing on that top with its pole exactly on the inside of one top triangle. The
// surface touches itself at that point: CGAL's autorefinement splits the triangle there and
// leaves two vertices at one position (what it leaves on the Collada duck, where the surface
// crosses itself), which every later self-intersection test and boolean trips over.
Mesh body_with_a_sphere_touching_its_top(double R, Mesh* body_out = nullptr, Mesh* sphere_out = nullptr) {
  Mesh body = make_revolved({{0, 0}, {0.6 * R, 0.2 * R}, {R, 0.8 * R}, {R, 2 * R}, {0, 2 * R}}, 12);
  // (0.6 R, 0.1 R) lies inside the top fan's triangle between 0° and 30°, on no edge.
  Mesh sphere = make_uv_sphere({0.6 * R, 0.1 * R, 2.5 * R}, 0.5 * R, 8, 16);
  Eigen::Index pole = 0;
  sphere.V.col(2).minCoeff(&pole);
  sphere.V(pole, 2) = 2 * R;  // exactly in the top's plane
  if (body_out) *body_out = body;
  if (sphere_out) *sphere_out = sphere;
  Mesh m = concatenate({body, sphere});
  m.source_path = "touching.obj";
  return m;
}

}  // namespace

TEST(MoldRepair, PartsTouchingAtAPointAreSeparatedAndTheBaseCutStillWorks) {
  const double R = 10 * mm;
  Mesh body, sphere;
  const Mesh model = body_with_a_sphere_touching_its_top(R, &body, &sphere);
  EXPECT_TRUE(diagnose_solid(model).self_intersecting);

  const MoldResult neg = make_negative_mold(model);
  const MoldResult pos = make_positive_mold(model);
  for (const MoldResult* r : {&neg, &pos}) {
    EXPECT_TRUE(edges_pair_up(r->mesh));
    EXPECT_TRUE(is_closed_solid(r->mesh));
    bool separated = false;
    for (const std::string& s : r->repairs) separated |= s.find("separated the parts") != std::string::npos;
    EXPECT_TRUE(separated) << "repairs do not mention the touching point";
    ASSERT_FALSE(r->warnings.empty());
    EXPECT_NE(r->warnings.front().find("cut the model flat 0.60 mm"), std::string::npos) << r->warnings.front();
  }
  // Volumes against the parts': the body's pointed bottom is a 12-sided pyramid whose
  // circumradius grows 3 mm per mm of height, so the slice cut off (height c) is 3 (3c)² c / 3.
  const double c = 0.6 * mm;
  const double model_volume = enclosed_volume(body) + enclosed_volume(sphere) - 9 * c * c * c;
  const Bounds b = bounds(model.V);
  const double box = (b.size().x() + 6 * mm) * (b.size().y() + 6 * mm) * (b.max.z() - c + 3 * mm);
  EXPECT_NEAR(neg.volume_m3, box - model_volume, 1e-3 * (box - model_volume));
  const double plate = (b.size().x() + 10 * mm) * (b.size().y() + 10 * mm) * 3 * mm;
  EXPECT_NEAR(pos.volume_m3, model_volume + plate, 1e-3 * (model_volume + plate));
  // The cavity is the model's surface, sphere and body, also next to where they touch.
  double worst = 0;
  for (Eigen::Index i = 0; i < model.V.rows(); ++i) {
    const Eigen::Vector3d p = model.V.row(i);
    if (p.z() < c + 0.1 * mm) continue;
    worst = std::max(worst, distance_to_mesh(apply(neg.model_to_mold, p), neg.mesh));
  }
  EXPECT_LT(worst, 0.05 * mm);
}

TEST(MoldRepair, TwoSpheresSharingAPoleAreSeparated) {
  // The same touch, already in the file: the upper sphere's pole is the lower one's.
  const double R = 10 * mm;
  const Mesh lower = make_uv_sphere({0, 0, R}, R, 12, 24);
  Mesh upper = make_uv_sphere({0, 0, 2.5 * R}, 0.5 * R, 12, 24);
  Eigen::Index pole = 0;
  upper.V.col(2).minCoeff(&pole);
  upper.V(pole, 2) = 2 * R;
  const Mesh model = concatenate({lower, upper});
  std::vector<std::string> repairs;
  const Mesh solid = prepare_solid(model, "snowman.obj", SolidRepairOptions{}, repairs);
  EXPECT_TRUE(is_closed_solid(solid));
  // Each pole moves 1 µm into its sphere: its fan, a pyramid over the 24-gon of the first
  // ring (circumradius r sin 15°), loses A δ / 3.
  const auto polygon_area = [](double r) { return 12 * r * r * std::sin(2 * std::numbers::pi / 24); };
  const double delta = 1e-6;
  const double fans = (polygon_area(R * std::sin(std::numbers::pi / 12)) +
                       polygon_area(0.5 * R * std::sin(std::numbers::pi / 12))) * delta / 3;
  const double expected = enclosed_volume(lower) + enclosed_volume(upper) - fans;
  EXPECT_NEAR(enclosed_volume(solid), expected, 1e-4 * fans);
  // The two poles are apart now, each moved 1 µm into its own sphere.
  std::vector<double> near_touch;
  for (Eigen::Index i = 0; i < solid.V.rows(); ++i) {
    const Eigen::Vector3d p = solid.V.row(i);
    if (p.head<2>().norm() < 1e-9 && std::abs(p.z() - 2 * R) < 1e-5) near_touch.push_back(p.z() - 2 * R);
  }
  ASSERT_EQ(near_touch.size(), 2u);
  std::sort(near_touch.begin(), near_touch.end());
  EXPECT_NEAR(near_touch[0], -1e-6, 1e-9);
  EXPECT_NEAR(near_touch[1], 1e-6, 1e-9);
  // With repair off such a model is refused, naming it.
  try {
    prepare_solid(model, "snowman.obj", SolidRepairOptions{false, 200}, repairs);
    FAIL() << "a model touching itself was accepted with repair off";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("snowman.obj"), std::string::npos) << e.what();
  }
}

TEST(NegativeMold, TheColladaDuckIsMoldedBothWays) {
  // Debian's assimp-testmodels duck: self-intersecting, no flat base (its belly is cut flat),
  // and after repair its surface touches itself at two points.
  const std::string duck = "/usr/share/assimp/models/Collada/duck.dae";
  if (!std::ifstream(duck).good()) GTEST_SKIP() << duck << " is not installed (Debian package assimp-testmodels)";
  Mesh model = load_model(duck);
  PlacementOptions place;
  place.up = "y";
  place.fit_m = 120 * mm;
  place_on_platform(model, place);
  const MoldResult neg = make_negative_mold(model);
  const MoldResult pos = make_positive_mold(model);
  for (const MoldResult* r : {&neg, &pos}) {
    EXPECT_TRUE(edges_pair_up(r->mesh));
    EXPECT_TRUE(is_closed_solid(r->mesh));
  }
  // Negative + positive = box + plate - model + model: both booleans agree on the model.
  const Bounds pb = bounds(pos.mesh.V);  // plate: footprint + 5 mm, 3 mm thick, under the model
  const double plate = pb.size().x() * pb.size().y() * 3 * mm;
  const double model_height = pb.size().z() - 3 * mm;
  const double box = (pb.size().x() - 10 * mm + 6 * mm) * (pb.size().y() - 10 * mm + 6 * mm) * (model_height + 3 * mm);
  EXPECT_NEAR(neg.volume_m3 + pos.volume_m3, box + plate, 1e-3 * (box + plate));
  const UndercutReport u = find_undercuts(model);
  EXPECT_GT(u.undercut_area_mm2, 0);  // its chin, tail and the belly's underside
}
