// Eq. (1) against 1/2 (F^T F - I) on random triangles; T and its inverse; the Appendix's
// triangle from three lengths.
#include <gtest/gtest.h>

#include <random>

#include "tf/sim/error.hpp"
#include "tf/sim/forming/green_strain.hpp"

using namespace tf::sim;

namespace {

struct RandomTriangles {
  std::mt19937 rng{12345};
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  // A 2D rest triangle with area bounded away from zero (CCW or CW, both must work).
  void rest(Vec2& q0, Vec2& q1, Vec2& q2) {
    do {
      q0 = Vec2(u(rng), u(rng));
      q1 = Vec2(u(rng), u(rng));
      q2 = Vec2(u(rng), u(rng));
    } while (std::abs((q1 - q0).x() * (q2 - q0).y() - (q1 - q0).y() * (q2 - q0).x()) < 0.2);
  }
  Vec3 point() { return Vec3(u(rng), u(rng), u(rng)); }
};

}  // namespace

TEST(GreenStrain, Eq1MatchesDeformationGradientOnRandomTriangles) {
  RandomTriangles r;
  for (int trial = 0; trial < 2000; ++trial) {
    Vec2 q0, q1, q2;
    r.rest(q0, q1, q2);
    const Vec3 x0 = r.point(), x1 = r.point(), x2 = r.point();
    const Mat2 eq1 = green_strain_eq1(q0, q1, q2, squared_edge_lengths(x0, x1, x2));
    const Mat2 fdef = green_strain_from_deformation_gradient(q0, q1, q2, x0, x1, x2);
    const double scale = 1.0 + fdef.norm();
    EXPECT_LT((eq1 - fdef).norm(), 1e-11 * scale) << "trial " << trial << "\n" << eq1 << "\n" << fdef;
  }
}

TEST(GreenStrain, KnownStretches) {
  // Unit right triangle stretched by 1.1 along x: eps_xx = (1.21 - 1) / 2, the rest 0.
  const Vec2 q0(0, 0), q1(1, 0), q2(0, 1);
  const Vec3 x0(0, 0, 0), x1(1.1, 0, 0), x2(0, 0, 1);  // also turned into the xz plane
  const Mat2 eps = green_strain_eq1(q0, q1, q2, squared_edge_lengths(x0, x1, x2));
  EXPECT_NEAR(eps(0, 0), 0.105, 1e-14);
  EXPECT_NEAR(eps(0, 1), 0.0, 1e-14);
  EXPECT_NEAR(eps(1, 1), 0.0, 1e-14);
  // A rigid motion gives zero strain.
  const Mat2 zero = green_strain_eq1(q0, q1, q2, squared_edge_lengths(Vec3(3, 2, 1), Vec3(3, 2, 2), Vec3(3, 1, 1)));
  EXPECT_LT(zero.norm(), 1e-14);
}

TEST(GreenStrain, TInverseRecoversSquaredLengthChanges) {
  RandomTriangles r;
  for (int trial = 0; trial < 500; ++trial) {
    Vec2 q0, q1, q2;
    r.rest(q0, q1, q2);
    const Mat3 T = strain_matrix_T(q0, q1, q2);
    const Vec3 s(r.u(r.rng), r.u(r.rng), r.u(r.rng));
    const Vec3 back = sq_length_change_for_strain(T, T * s);
    EXPECT_LT((back - s).norm(), 1e-10 * (1 + s.norm()));
  }
}

TEST(GreenStrain, DegenerateRestTriangleIsAnError) {
  EXPECT_THROW(strain_matrix_T(Vec2(0, 0), Vec2(1, 0), Vec2(2, 0)), Error);
}

TEST(GreenStrain, TriangleFromSquaredLengthsReproducesLengths) {
  RandomTriangles r;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 x0 = r.point(), x1 = r.point(), x2 = r.point();
    const Vec3 l2 = squared_edge_lengths(x0, x1, x2);
    Vec2 q0, q1, q2;
    ASSERT_TRUE(triangle_from_sq_lengths(l2, q0, q1, q2));
    const Vec3 back((q2 - q1).squaredNorm(), (q0 - q2).squaredNorm(), (q1 - q0).squaredNorm());
    EXPECT_LT((back - l2).norm(), 1e-11 * l2.norm());
    EXPECT_GT(q2.y(), 0.0);
  }
  Vec2 a, b, c;
  EXPECT_FALSE(triangle_from_sq_lengths(Vec3(1, 1, 4), a, b, c));   // 1 + 1 = 2: flat
  EXPECT_FALSE(triangle_from_sq_lengths(Vec3(1, 1, 9), a, b, c));   // violates the inequality
  EXPECT_FALSE(triangle_from_sq_lengths(Vec3(1, -1, 1), a, b, c));  // negative squared length
  EXPECT_FALSE(triangle_from_sq_lengths(Vec3(1, NAN, 1), a, b, c));
}

TEST(GreenStrain, GramMatrixOfEdgeNormals) {
  const Vec2 q0(0.1, 0.2), q1(1.3, -0.1), q2(0.4, 0.9);
  const Vec3 l2((q2 - q1).squaredNorm(), (q0 - q2).squaredNorm(), (q1 - q0).squaredNorm());
  const Vec2 e[3] = {q2 - q1, q0 - q2, q1 - q0};
  const Mat3 G = edge_normal_gram(l2);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(G(i, j), e[i].dot(e[j]), 1e-14);
}

TEST(GreenStrain, FrobeniusNormCountsShearTwice) {
  EXPECT_NEAR(strain_frobenius_norm(Vec3(0.0, 0.1, 0.0)), std::sqrt(0.02), 1e-15);
  EXPECT_NEAR(strain_frobenius_norm(strain_vector(strain_tensor(Vec3(0.3, -0.2, 0.1)))),
              strain_tensor(Vec3(0.3, -0.2, 0.1)).norm(), 1e-15);
}
