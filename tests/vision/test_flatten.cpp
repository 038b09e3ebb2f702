// ARAP flattening: a developable surface flattens isometrically, with one factorisation;
// orientation is kept; surfaces that are not disks are refused with what to do.
#include <gtest/gtest.h>

#include <cmath>

#include "tf/sim/error.hpp"
#include "tf/vision/flatten.hpp"

using namespace tf::vision;

namespace {

// A rectangle of nx x ny cells rolled onto a cylinder of radius r (mm): developable.
void rolled_sheet(int nx, int ny, double w, double h, double r, tf::sim::Vertices& V, tf::sim::Faces& F) {
  V.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double s = w * i / nx - 0.5 * w, y = h * j / ny;
      V.row(j * (nx + 1) + i) << r * std::sin(s / r), y, r * (1 - std::cos(s / r));
    }
  F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      F.row(f++) << a, b, d;
      F.row(f++) << a, d, c;
    }
}

std::string error_of(const tf::sim::Faces& F, int nv) {
  try {
    require_disk(surface_topology(F, nv), "scan.obj");
  } catch (const tf::sim::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Flatten, DevelopableSurfaceFlattensIsometricallyWithOneFactorisation) {
  tf::sim::Vertices V;
  tf::sim::Faces F;
  rolled_sheet(40, 30, 120.0, 80.0, 45.0, V, F);
  const FlattenResult r = flatten_arap(V, F, "rolled");
  EXPECT_EQ(r.factorisations, 1);
  EXPECT_GE(r.solves, 2);
  EXPECT_EQ(r.solves % 2, 0);  // u and v per iteration
  double worst = 0;
  int positive = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      const double l3 = (V.row(a) - V.row(b)).norm(), l2 = (r.flat.row(a) - r.flat.row(b)).norm();
      worst = std::max(worst, std::abs(l2 - l3) / l3);
    }
    const Eigen::Vector2d p = r.flat.row(F(f, 0)), q = r.flat.row(F(f, 1)), s = r.flat.row(F(f, 2));
    positive += (q - p).x() * (s - p).y() - (s - p).x() * (q - p).y() > 0;
  }
  std::printf("rolled sheet: worst relative edge-length change %.2e, %d solves\n", worst, r.solves);
  EXPECT_LT(worst, 1e-3);
  EXPECT_EQ(positive, F.rows());  // faces CCW seen from +z (their normal side) stay CCW
}

TEST(Flatten, TopologyOfDisksAndOthers) {
  tf::sim::Vertices V;
  tf::sim::Faces F;
  rolled_sheet(4, 3, 4, 3, 100, V, F);
  const SurfaceTopology t = surface_topology(F, static_cast<int>(V.rows()));
  EXPECT_TRUE(t.is_disk());
  EXPECT_EQ(t.euler_characteristic(), 1);
  EXPECT_EQ(error_of(F, static_cast<int>(V.rows())), "");

  // A closed surface: a tetrahedron.
  tf::sim::Faces tet(4, 3);
  tet << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  const std::string closed = error_of(tet, 4);
  EXPECT_NE(closed.find("scan.obj: the scan is not a disk"), std::string::npos) << closed;
  EXPECT_NE(closed.find("cut it open"), std::string::npos) << closed;

  // A hole: the 4 x 3 grid without its two middle faces.
  tf::sim::Faces holed(F.rows() - 2, 3);
  for (Eigen::Index f = 0, k = 0; f < F.rows(); ++f)
    if (f != 10 && f != 11) holed.row(k++) = F.row(f);
  const SurfaceTopology th = surface_topology(holed, static_cast<int>(V.rows()));
  EXPECT_EQ(th.boundary_loops, 2);
  EXPECT_NE(error_of(holed, static_cast<int>(V.rows())).find("holes"), std::string::npos);

  // Two pieces.
  tf::sim::Faces two(2, 3);
  two << 0, 1, 2, 3, 4, 5;
  EXPECT_NE(error_of(two, 6).find("2 separate pieces"), std::string::npos);
}

TEST(Flatten, NotADiskThrowsBeforeCgal) {
  tf::sim::Vertices V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  tf::sim::Faces tet(4, 3);
  tet << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  EXPECT_THROW(flatten_arap(V, tet, "tet.obj"), tf::sim::Error);
}
