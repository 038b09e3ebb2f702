// The rasteriser against pictures whose every pixel is known: an orthographic square fills
// exactly the pixels whose centres it covers, the nearer of two overlapping triangles wins
// whichever is drawn first, textures come out the right way up through per-corner UVs, and a
// perspective camera shrinks an object by the ratio of distances.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "tf/sim/error.hpp"
#include "tf/sim/print/render.hpp"

using namespace tf::sim;

namespace {

RenderMesh square(double half, double z, Eigen::Vector3d rgb) {
  RenderMesh m;
  m.V.resize(4, 3);
  m.V << -half, -half, z, half, -half, z, half, half, z, -half, half, z;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  m.base_rgb = rgb;
  return m;
}

RenderOptions top_ortho(int n, double height) {
  RenderOptions o;
  o.width = n;
  o.height = n;
  o.camera.perspective = false;
  o.camera.eye = {0, 0, 10};
  o.camera.target = {0, 0, 0};
  o.camera.up = {0, 1, 0};
  o.camera.ortho_height = height;
  o.shade = false;
  o.background_rgb = {0, 0, 0};
  return o;
}

const std::uint8_t* px(const Image& im, int x, int y) { return &im.rgb[(static_cast<size_t>(y) * im.width + x) * 3]; }

}  // namespace

TEST(Render, OrthographicSquareCoversExactlyItsPixels) {
  // 100 px over 10 units: the square [-2.5, 2.5]^2 covers pixel centres 25.5 .. 74.5.
  const RenderResult r = render(square(2.5, 0, {1, 0, 0}), top_ortho(100, 10.0));
  int covered = 0;
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const bool inside = x >= 25 && x < 75 && y >= 25 && y < 75;
      const bool red = px(r.image, x, y)[0] == 255;
      EXPECT_EQ(inside, red) << x << "," << y;
      covered += red;
      if (inside) {
        EXPECT_NEAR(r.depth[y * 100 + x], 10.0, 1e-5);
      }
    }
  EXPECT_EQ(covered, 50 * 50);
}

TEST(Render, DepthTestKeepsTheNearerSurfaceInEitherOrder) {
  for (int order = 0; order < 2; ++order) {
    RenderMesh near = square(1, 1.0, {0, 1, 0}), far = square(2, -1.0, {0, 0, 1});
    RenderMesh both;
    const RenderMesh& first = order ? near : far;
    const RenderMesh& second = order ? far : near;
    both.V.resize(8, 3);
    both.V << first.V, second.V;
    both.F.resize(4, 3);
    both.F << first.F, second.F.array() + 4;
    both.face_rgb.resize(4, 3);
    both.face_rgb << first.base_rgb.transpose(), first.base_rgb.transpose(), second.base_rgb.transpose(),
        second.base_rgb.transpose();
    const RenderResult r = render(both, top_ortho(40, 8.0));
    EXPECT_EQ(px(r.image, 20, 20)[1], 255) << "centre shows the near (green) square, order " << order;
    EXPECT_EQ(px(r.image, 20, 20)[2], 0);
    EXPECT_EQ(px(r.image, 20, 12)[2], 255) << "outside the near square the far (blue) one shows";
  }
}

TEST(Render, TextureThroughPerCornerUvsIsUprightAndUnmirrored) {
  // A 2x2 texture: top-left red, top-right green, bottom-left blue, bottom-right white.
  Image tex;
  tex.width = tex.height = 2;
  tex.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  RenderMesh m = square(1, 0, {0, 0, 0});
  m.UV.resize(4, 2);
  m.UV << 0, 0, 1, 0, 1, 1, 0, 1;
  m.FUV = m.F;
  m.face_texture = Eigen::VectorXi::Zero(2);
  m.textures = {&tex};
  const RenderResult r = render(m, top_ortho(20, 2.0));
  auto rgb = [&](int x, int y) {
    const std::uint8_t* p = px(r.image, x, y);
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  // Pixel centre 5.5 of 20 is u = 0.275: 0.05 texel right of the first texel centre (1/4), so
  // the bilinear value is 95 % that texel and 5 % its right neighbour; same vertically.
  auto expect = [&](int x, int y, std::array<double, 3> own, std::array<double, 3> right,
                    std::array<double, 3> below, std::array<double, 3> diag) {
    for (int k = 0; k < 3; ++k) {
      const double v = 0.95 * (0.95 * own[k] + 0.05 * right[k]) + 0.05 * (0.95 * below[k] + 0.05 * diag[k]);
      EXPECT_NEAR(rgb(x, y)[k], v, 1.0) << x << "," << y << " channel " << k;
    }
  };
  const std::array<double, 3> R{255, 0, 0}, G{0, 255, 0}, B{0, 0, 255}, Wh{255, 255, 255};
  expect(5, 5, R, G, B, Wh);      // top-left is red
  expect(14, 14, Wh, B, G, R);    // bottom-right is white (its neighbours wrap around)
  EXPECT_GT(rgb(14, 5)[1], 200);  // top-right green
  EXPECT_GT(rgb(5, 14)[2], 200);  // bottom-left blue
}

TEST(Render, PerspectiveShrinksWithDistance) {
  RenderOptions o = top_ortho(200, 1);
  o.camera.perspective = true;
  o.camera.fov_y_deg = 60;
  auto width_px = [&](double eye_z) {
    o.camera.eye = {0, 0, eye_z};
    const RenderResult r = render(square(1, 0, {1, 1, 1}), o);
    int n = 0;
    for (int x = 0; x < 200; ++x) n += px(r.image, x, 100)[0] == 255;
    return n;
  };
  // Square of half-size 1 at distance d: half-width in pixels = 100 / tan(30 deg) / d.
  for (double d : {4.0, 8.0}) EXPECT_NEAR(width_px(d), 2 * 100 / std::tan(M_PI / 6) / d, 2.0);
}

TEST(Render, LambertShadingFollowsTheLight) {
  RenderOptions o = top_ortho(10, 4);
  o.shade = true;
  o.ambient = 0.2;
  o.light_dir = {0, std::sqrt(3.0), 1};  // 60 degrees from the square's normal: cos = 0.5
  const RenderResult r = render(square(1, 0, {1, 1, 1}), o);
  EXPECT_NEAR(px(r.image, 5, 5)[0], std::lround(255 * (0.2 + 0.8 * 0.5)), 1);
}

TEST(Render, TextureSamplerHitsTexelCentresAndWraps) {
  Image tex;
  tex.width = 2;
  tex.height = 1;
  tex.rgb = {0, 0, 0, 200, 100, 50};
  EXPECT_NEAR(sample_texture(tex, 0.25, 0.5)(0), 0.0, 1e-12);
  EXPECT_NEAR(sample_texture(tex, 0.75, 0.5)(0), 200 / 255.0, 1e-12);
  EXPECT_NEAR(sample_texture(tex, 0.5, 0.5)(1), 50 / 255.0, 1e-12);   // halfway
  EXPECT_NEAR(sample_texture(tex, 1.0, 0.5)(2), 25 / 255.0, 1e-12);   // wraps: half of texel 1 and 0
  EXPECT_NEAR(sample_texture(tex, 1.25, 0.5)(0), 0.0, 1e-12);
}

TEST(Render, BadInputIsRefused) {
  RenderMesh m = square(1, 0, {1, 1, 1});
  RenderOptions o = top_ortho(10, 4);
  o.width = 0;
  EXPECT_THROW(render(m, o), Error);
  o = top_ortho(10, 4);
  o.camera.target = o.camera.eye;
  EXPECT_THROW(render(m, o), Error);
  o = top_ortho(10, 4);
  m.F(0, 0) = 99;
  EXPECT_THROW(render(m, o), Error);
}
