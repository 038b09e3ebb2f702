// The model regions the print cannot reach, through prepare as a user runs it: a T-shaped ridge
// (made in the test) lists the faces under its cap, their areas by reason and the centroid against
// the geometry, reason undercut, hatched cyan on preview.png with a legend, one terminal line; a low pyramid lists none (its base, the
// one face set it does not reach, is left out). find_unreached_regions on its own: regions split
// where no edge joins them, areas and centroids exact, the reason from the undercut classes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <tuple>

#include "tf/host/prepare.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/print/unreached_regions.hpp"

using namespace tf;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tf_prepare_unreached_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A closed solid of square columns: cell (i, j) of `cell` mm is height(i, j) mm tall, centred on
// the origin. Walls stand between columns of different heights and around the outside; the
// vertices are shared (a welded, manifold mesh as long as no grid point sees three heights).
struct Solid {
  std::vector<Eigen::Vector3d> V;  // mm
  std::vector<std::array<int, 3>> F;
};

template <typename H>
Solid columns(int nx, int ny, double cell, H height) {
  Solid s;
  std::map<std::tuple<int, int, double>, int> id;
  const double x0 = -0.5 * nx * cell, y0 = -0.5 * ny * cell;
  auto v = [&](int i, int j, double z) {
    auto [it, fresh] = id.emplace(std::make_tuple(i, j, z), static_cast<int>(s.V.size()));
    if (fresh) s.V.emplace_back(x0 + i * cell, y0 + j * cell, z);
    return it->second;
  };
  auto quad = [&](int a, int b, int c, int d) {
    s.F.push_back({a, b, c});
    s.F.push_back({a, c, d});
  };
  auto h = [&](int i, int j) { return i < 0 || j < 0 || i >= nx || j >= ny ? 0.0 : height(i, j); };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const double z = h(i, j);
      quad(v(i, j, z), v(i + 1, j, z), v(i + 1, j + 1, z), v(i, j + 1, z));
      quad(v(i, j, 0), v(i, j + 1, 0), v(i + 1, j + 1, 0), v(i + 1, j, 0));
    }
  // Walls on the grid lines x = i (between columns i-1 and i) and y = j.
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const double a = h(i - 1, j), b = h(i, j);
      if (a > b) quad(v(i, j, b), v(i, j + 1, b), v(i, j + 1, a), v(i, j, a));  // faces +x
      if (b > a) quad(v(i, j + 1, a), v(i, j, a), v(i, j, b), v(i, j + 1, b));  // faces -x
    }
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double a = h(i, j - 1), b = h(i, j);
      if (a > b) quad(v(i + 1, j, b), v(i, j, b), v(i, j, a), v(i + 1, j, a));  // faces +y
      if (b > a) quad(v(i, j, a), v(i + 1, j, a), v(i + 1, j, b), v(i, j, b));  // faces -y
    }
  return s;
}

void write_obj(const Solid& s, const fs::path& p) {
  std::ofstream f(p);
  for (const auto& x : s.V) f << "v " << x.x() << " " << x.y() << " " << x.z() << "\n";
  for (const auto& t : s.F) f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

sim::Mesh mesh_m(const Solid& s) {
  sim::Mesh m;
  m.V.resize(static_cast<Eigen::Index>(s.V.size()), 3);
  for (size_t i = 0; i < s.V.size(); ++i) m.V.row(i) = s.V[i].transpose() * 1e-3;
  m.F.resize(static_cast<Eigen::Index>(s.F.size()), 3);
  for (size_t i = 0; i < s.F.size(); ++i) m.F.row(i) << s.F[i][0], s.F[i][1], s.F[i][2];
  return m;
}

host::PrepareResult prepare(const fs::path& model, const fs::path& out) {
  host::PrepareOptions o;
  o.model_path = model.string();
  o.out_dir = out.string();
  o.triangles = 1500;
  o.print.dpi = 50;
  o.preview_width_px = 400;
  o.preview_height_px = 300;
  return host::run_prepare(o);
}

nlohmann::json report(const fs::path& out) {
  std::ifstream f(out / "report.json");
  return nlohmann::json::parse(f);
}

// Preview pixels of the hatch colour (cyan, kUnreachedRgb in prepare.cpp).
long cyan_pixels(const sim::Image& im, int rows_from_top) {
  long n = 0;
  for (int y = 0; y < std::min(rows_from_top, im.height); ++y)
    for (int x = 0; x < im.width; ++x) {
      const std::uint8_t* p = &im.rgb[(static_cast<size_t>(y) * im.width + x) * 3];
      if (p[0] < 20 && std::abs(p[1] - 191) < 8 && p[2] > 245) ++n;
    }
  return n;
}

// A T-shaped ridge: a stem 20 mm wide and 10 mm tall under a cap 50 mm wide and 6 mm thick,
// 40 mm long (along y), every edge split into pieces of at most 2.5 mm so the faces are small.
// Under each side of the cap: its underside (15 x 40 mm, facing down) and the stem's wall
// (10 x 40 mm, under the cap): no sheet coming from above gets there.
Solid t_ridge() {
  Solid s;
  std::map<std::tuple<long, long, long>, int> id;
  auto v = [&](double x, double y, double z) {
    const auto key = std::make_tuple(std::lround(x * 1e4), std::lround(y * 1e4), std::lround(z * 1e4));
    auto [it, fresh] = id.emplace(key, static_cast<int>(s.V.size()));
    if (fresh) s.V.emplace_back(x, y, z);
    return it->second;
  };
  using P = Eigen::Vector2d;  // (x, z)
  auto split = [](const std::vector<P>& corners) {  // a closed CCW outline, edges split
    std::vector<P> out;
    for (size_t i = 0; i < corners.size(); ++i) {
      const P a = corners[i], b = corners[(i + 1) % corners.size()];
      const int n = static_cast<int>(std::ceil((b - a).norm() / 2.5 - 1e-9));
      for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (double(k) / n));
    }
    return out;
  };
  const std::vector<P> outline = split({{-10, 0}, {10, 0}, {10, 10}, {25, 10}, {25, 16}, {-25, 16}, {-25, 10}, {-10, 10}});
  const std::vector<P> stem = split({{-10, 0}, {10, 0}, {10, 10}, {-10, 10}});
  const std::vector<P> cap = split({{-25, 10}, {-10, 10}, {10, 10}, {25, 10}, {25, 16}, {-25, 16}});
  const int ny = 16;
  const double y0 = -20, dy = 40.0 / ny;
  // Sides: outward is (dz, -dx) for a CCW outline in (x right, z up).
  for (size_t i = 0; i < outline.size(); ++i) {
    const P a = outline[i], b = outline[(i + 1) % outline.size()];
    for (int j = 0; j < ny; ++j) {
      const double ya = y0 + j * dy, yb = ya + dy;
      const int A0 = v(a.x(), ya, a.y()), B0 = v(b.x(), ya, b.y()), B1 = v(b.x(), yb, b.y()), A1 = v(a.x(), yb, a.y());
      s.F.push_back({A0, B1, B0});
      s.F.push_back({A0, A1, B1});
    }
  }
  // Ends: fans from each convex piece's centre; CCW in (x, z) faces -y.
  for (const auto* piece : {&stem, &cap}) {
    P c = P::Zero();
    for (const P& p : *piece) c += p / double(piece->size());
    for (size_t i = 0; i < piece->size(); ++i) {
      const P p = (*piece)[i], q = (*piece)[(i + 1) % piece->size()];
      s.F.push_back({v(c.x(), y0, c.y()), v(p.x(), y0, p.y()), v(q.x(), y0, q.y())});
      s.F.push_back({v(c.x(), -y0, c.y()), v(q.x(), -y0, q.y()), v(p.x(), -y0, p.y())});
    }
  }
  return s;
}

}  // namespace

TEST(PrepareUnreached, OverhangIsAnUndercutRegionHatchedOnThePreview) {
  const fs::path d = temp_dir("ridge");
  write_obj(t_ridge(), d / "ridge.obj");
  const host::PrepareResult r = prepare(d / "ridge.obj", d / "out");
  const nlohmann::json j = report(d / "out");
  const auto& regions = j["print"]["unreached_regions"];
  ASSERT_FALSE(regions.empty());
  // Under the cap: the undersides 2 x 15 x 40 = 1200 mm² (facing down: undercut) and the stem's
  // walls 2 x 10 x 40 = 800 mm² (under the cap: hidden). The regions never hold more than the
  // geometry, and at least 75 % of each (the sheet draping over the ridge's ends wraps a little
  // way under the cap's corners); the stem's end faces may join them (bridged, at most 2 x 200).
  double area = 0, undercut = 0, hidden = 0, bridged = 0;
  for (const auto& g : regions) {
    area += g["area_mm2"].get<double>();
    undercut += g["undercut_area_mm2"].get<double>();
    hidden += g["hidden_area_mm2"].get<double>();
    bridged += g["bridged_area_mm2"].get<double>();
    // Undercuts, or single model faces at the cap's four vertical corners that the 9 mm lattice
    // bridges from the cap to the plate (since the gluing-squeeze refusal, Dec 21: four faces of
    // 2.5 mm² at x = +-25, y = +-19.2 mm; before, gluing projected sheet vertices sideways onto
    // them): smaller than one sheet triangle (about 35 mm² here).
    if (g["reason"] != "undercut") {
      EXPECT_EQ(g["reason"], "bridged") << g.dump(1);
      EXPECT_LT(g["area_mm2"].get<double>(), 10.0) << g.dump(1);
      EXPECT_GT(std::abs(g["at_mm"][0].get<double>()), 24.0) << g.dump(1);
    }
  }
  EXPECT_NEAR(area, undercut + hidden + bridged, 1e-6);
  EXPECT_LE(undercut, 1200.0 + 1e-6);
  EXPECT_GE(undercut, 0.75 * 1200.0);
  EXPECT_LE(hidden, 800.0 + 1e-6);
  EXPECT_GE(hidden, 0.75 * 800.0);
  EXPECT_LE(bridged, 400.0 + 1e-6);
  // Where: the largest region lies under the cap (z between the plate and the cap's underside)
  // and, the ridge being symmetric, the regions' area-weighted centre is on its axis.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& g : regions)
    for (int k = 0; k < 3; ++k) c(k) += g["area_mm2"].get<double>() * g["at_mm"][k].get<double>() / area;
  EXPECT_NEAR(c.x(), 0.0, 1.5) << regions.dump(1);
  EXPECT_NEAR(c.y(), 0.0, 1.5);
  EXPECT_GT(c.z(), 5.0);
  EXPECT_LT(c.z(), 10.0);
  // The base (20 x 40 mm under the stem) is not a region: it is reported apart.
  EXPECT_NEAR(j["print"]["unreached_base_area_mm2"].get<double>(), 20.0 * 40.0, 1.0);
  // One terminal line names them.
  int lines = 0;
  for (const std::string& w : r.warnings)
    if (w.find("the sheet does not reach") != std::string::npos) {
      ++lines;
      EXPECT_NE(w.find(std::to_string(regions.size()) + " model region"), std::string::npos) << w;
      EXPECT_NE(w.find("undercut"), std::string::npos) << w;
    }
  EXPECT_EQ(lines, 1);
  // The preview hatches them in cyan (above the legend band, which has the swatch).
  const sim::Image pv = sim::load_image((d / "out" / "preview.png").string());
  EXPECT_GT(cyan_pixels(pv, pv.height - 40), 30);
  fs::remove_all(d);
}

TEST(PrepareUnreached, LowPyramidHasNone) {
  const fs::path d = temp_dir("pyramid");
  // A stepped pyramid would have walls; a true one: 60 x 60 mm base, 12 mm high, each side
  // split into 16 triangles, the base a fan from its centre over the sides' edge points.
  Solid s;
  const int k = 4;
  const double a = 30, hgt = 12;
  const Eigen::Vector3d apex(0, 0, hgt);
  const Eigen::Vector3d c[4] = {{-a, -a, 0}, {a, -a, 0}, {a, a, 0}, {-a, a, 0}};
  std::map<std::tuple<long, long, long>, int> id;
  auto v = [&](const Eigen::Vector3d& p) {
    const auto key = std::make_tuple(std::lround(p.x() * 1e4), std::lround(p.y() * 1e4), std::lround(p.z() * 1e4));
    auto [it, fresh] = id.emplace(key, static_cast<int>(s.V.size()));
    if (fresh) s.V.push_back(p);
    return it->second;
  };
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector3d p = c[side], q = c[(side + 1) % 4];
    auto at = [&](int u, int w) { return v(p + (q - p) * (double(u) / k) + (apex - p) * (double(w) / k)); };
    for (int w = 0; w < k; ++w)
      for (int u = 0; u + w < k; ++u) {
        s.F.push_back({at(u, w), at(u + 1, w), at(u, w + 1)});
        if (u + w + 1 < k) s.F.push_back({at(u + 1, w), at(u + 1, w + 1), at(u, w + 1)});
      }
  }
  const int centre = v({0, 0, 0});
  for (int side = 0; side < 4; ++side)
    for (int u = 0; u < k; ++u) {
      const Eigen::Vector3d p = c[side], q = c[(side + 1) % 4];
      s.F.push_back({centre, v(p + (q - p) * (double(u + 1) / k)), v(p + (q - p) * (double(u) / k))});
    }
  write_obj(s, d / "pyramid.obj");
  const host::PrepareResult r = prepare(d / "pyramid.obj", d / "out");
  const nlohmann::json j = report(d / "out");
  EXPECT_TRUE(j["print"]["unreached_regions"].empty()) << j["print"]["unreached_regions"].dump(1);
  EXPECT_NEAR(j["print"]["unreached_base_area_mm2"].get<double>(), 60.0 * 60.0, 1.0);
  for (const std::string& w : r.warnings) EXPECT_EQ(w.find("the sheet does not reach"), std::string::npos) << w;
  const sim::Image pv = sim::load_image((d / "out" / "preview.png").string());
  EXPECT_EQ(cyan_pixels(pv, pv.height), 0);
  fs::remove_all(d);
}

TEST(UnreachedRegions, SplitWhereNoEdgeJoinsAreasCentroidsAndReasons) {
  // Two 2 mm pits in a 10 x 4 cell block (2 mm cells, 6 mm tall, pits 3 mm deep), nothing reached.
  const Solid s = columns(10, 4, 2.0, [](int i, int j) { return (i == 2 || i == 7) && (j == 1 || j == 2) ? 3.0 : 6.0; });
  const sim::Mesh m = mesh_m(s);
  std::vector<char> reached(m.F.rows(), 1);
  // Unreach both pits' walls and floors (centroids inside a pit's footprint, from its floor up
  // to below the top) and the base.
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d ctr = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3.0 * 1e3;
    const double e = 1e-9;
    const bool in_pit = ctr.z() > 3.0 - e && ctr.z() < 6.0 - e && std::abs(ctr.y()) <= 2.0 + e &&
                        std::abs(std::abs(ctr.x()) - 5.0) <= 1.0 + e;
    if (in_pit || ctr.z() < e) reached[f] = 0;
  }
  sim::UndercutReport none;
  const sim::UnreachedRegions u = sim::find_unreached_regions(m, reached, none);
  ASSERT_EQ(u.regions.size(), 2u);
  // Each pit: floor 4 x 2 = 8 mm², walls (2 + 4 + 2 + 4) * 3 = 36 mm², centroid at x = -5 / +5,
  // y = 0, z = (8 * 3 + 36 * 4.5) / 44.
  for (const sim::UnreachedRegion& r : u.regions) {
    EXPECT_NEAR(r.area_mm2, 44.0, 1e-6);
    EXPECT_NEAR(std::abs(r.at_mm.x()), 5.0, 1e-6);
    EXPECT_NEAR(r.at_mm.y(), 0.0, 1e-6);
    EXPECT_NEAR(r.at_mm.z(), (8 * 3 + 36 * 4.5) / 44.0, 1e-6);
    EXPECT_EQ(r.reason, "bridged");
  }
  EXPECT_NEAR(u.regions[0].at_mm.x() + u.regions[1].at_mm.x(), 0.0, 1e-6);
  EXPECT_NEAR(u.base_area_mm2, 20.0 * 8.0, 1e-6);
  // With the undercut classes, the faces read as hidden (occluded) give the reason.
  sim::UndercutReport cls;
  cls.face_class.assign(m.F.rows(), sim::SurfaceClass::occluded);
  EXPECT_EQ(sim::find_unreached_regions(m, reached, cls).regions[0].reason, "hidden");
  // A threshold above a pit's area counts them apart.
  const sim::UnreachedRegions small = sim::find_unreached_regions(m, reached, none, 50.0);
  EXPECT_TRUE(small.regions.empty());
  EXPECT_EQ(small.small_regions, 2);
  EXPECT_NEAR(small.small_area_mm2, 88.0, 1e-6);
  EXPECT_THROW(sim::find_unreached_regions(m, std::vector<char>(3, 0), none), sim::Error);
}

TEST(UnreachedRegions, TheBaseIsWhatFindUndercutsCallsBaseSoALiftedModelHasNone) {
  // A 20 x 8 x 6 mm block whose underside alone is not reached. On the platform (z = 0) the
  // underside is the base: left out. Lifted 5 mm off z = 0 it does not stand on anything: its
  // underside faces down over empty space, an undercut region of 160 mm² centred under the
  // block, and no base. (The lowest plane of the model is not the platform.)
  const Solid s = columns(10, 4, 2.0, [](int, int) { return 6.0; });
  for (const double lift_mm : {0.0, 5.0}) {
    sim::Mesh m = mesh_m(s);
    m.V.col(2).array() += lift_mm * 1e-3;
    std::vector<char> reached(m.F.rows(), 1);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      if (m.V(m.F(f, 0), 2) + m.V(m.F(f, 1), 2) + m.V(m.F(f, 2), 2) < 3 * (lift_mm + 1e-6) * 1e-3) reached[f] = 0;
    for (const bool given : {true, false}) {  // the classes as prepare passes them, or computed inside
      const sim::UnreachedRegions u =
          sim::find_unreached_regions(m, reached, given ? sim::find_undercuts(m) : sim::UndercutReport{});
      SCOPED_TRACE("lift " + std::to_string(lift_mm) + " mm, classes " + (given ? "given" : "computed"));
      if (lift_mm == 0.0) {
        EXPECT_TRUE(u.regions.empty());
        EXPECT_NEAR(u.base_area_mm2, 160.0, 1e-6);
      } else {
        ASSERT_EQ(u.regions.size(), 1u);
        EXPECT_NEAR(u.regions[0].area_mm2, 160.0, 1e-6);
        EXPECT_NEAR(u.regions[0].undercut_area_mm2, 160.0, 1e-6);
        EXPECT_EQ(u.regions[0].reason, "undercut");
        EXPECT_NEAR(u.regions[0].at_mm.z(), lift_mm, 1e-6);
        EXPECT_NEAR(u.regions[0].at_mm.head<2>().norm(), 0.0, 1e-6);
        EXPECT_NEAR(u.base_area_mm2, 0.0, 1e-9);
        EXPECT_NE(sim::unreached_regions_line(u).find("undercut"), std::string::npos);
      }
    }
  }
  // A report that belongs to another model is refused.
  sim::UndercutReport other;
  other.face_class.assign(3, sim::SurfaceClass::reachable);
  const sim::Mesh m = mesh_m(s);
  EXPECT_THROW(sim::find_unreached_regions(m, std::vector<char>(m.F.rows(), 0), other), sim::Error);
}

TEST(PrepareUnreached, ASlotNarrowerThanTheSheetsTrianglesIsAFindingWithTheTrianglesToRefineTo) {
  // A 62 x 20 x 12 mm block with a slot 4 mm wide, 16 mm long and 9 mm deep in it (2 x 8 columns
  // of 2 mm at 3 mm, walled at both ends so no grid point sees three heights: a closed solid),
  // at 1500 sheet triangles (about 9 mm edges): the sheet cannot resolve the slot, so prepare
  // says so (not blocking), where, and the --triangles that put two across it.
  const fs::path d = temp_dir("slot");
  const Solid s = columns(31, 10, 2.0, [](int i, int j) { return (i == 15 || i == 16) && j >= 1 && j <= 8 ? 3.0 : 12.0; });
  write_obj(s, d / "slot.obj");
  const host::PrepareResult r = prepare(d / "slot.obj", d / "out");
  const nlohmann::json j = report(d / "out");
  int found = 0;
  for (const nlohmann::json& f : j["formability"]["findings"]) {
    if (f["kind"] != "narrow_feature") continue;
    ++found;
    EXPECT_FALSE(f["blocking"].get<bool>());
    EXPECT_NEAR(f["value"].get<double>(), 4.0, 1.2) << f.dump();           // width, to a grid cell
    EXPECT_NEAR(f["at_mm"][0].get<double>(), 1.0, 1.2) << f.dump();         // slot centre x = 1 mm (columns 15, 16)
    EXPECT_NEAR(f["at_mm"][1].get<double>(), 0.0, 1.2) << f.dump();
    EXPECT_NEAR(f["at_mm"][2].get<double>(), 3.0, 0.05) << f.dump();        // its floor
    EXPECT_NE(f["message"].get<std::string>().find("--triangles "), std::string::npos);
  }
  EXPECT_EQ(found, 1) << j["formability"]["findings"].dump(1);
  EXPECT_EQ(j["surface"]["kind"], "closed");
  bool said = false;
  for (const std::string& w : r.warnings) said |= w.find("narrow feature") != std::string::npos;
  EXPECT_TRUE(said);
  fs::remove_all(d);
}
