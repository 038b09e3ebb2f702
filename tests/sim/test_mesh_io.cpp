// Model import and export: round trips, the real textured duck, and every unreadable-file case.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "mesh_test_files.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace fs = std::filesystem;
using namespace tf::sim;
using tf::sim::testing::temp_dir;
using tf::sim::testing::write_text;

namespace {

const char* kDuck = "/usr/share/assimp/models/Collada/duck.dae";

// A two-triangle square in millimetres with UVs and a material whose texture is `texture`.
std::string square_obj(const fs::path& dir, const std::string& texture) {
  write_text(dir / "sq.mtl", "newmtl skin\nKd 0.5 0.25 1\nmap_Kd " + texture + "\n");
  return write_text(dir / "sq.obj",
                    "mtllib sq.mtl\nusemtl skin\n"
                    "v 0 0 0\nv 10 0 0\nv 10 20 0\nv 0 20 0\n"
                    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                    "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n");
}

Image checker(int w, int h) {
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) img.rgb[(static_cast<size_t>(y) * w + x) * 3 + c] = static_cast<std::uint8_t>(x * 10 + y * 3 + c * 50);
  return img;
}

void expect_error_mentions(const std::function<void()>& f, const std::string& a, const std::string& b) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(a), std::string::npos) << msg;
    EXPECT_NE(msg.find(b), std::string::npos) << msg;
  }
}

}  // namespace

TEST(MeshIo, ObjIsReadInMillimetresWeldedWithUvsAndTexture) {
  const auto dir = temp_dir();
  write_png(checker(8, 4), (dir / "tex.png").string());
  const Mesh m = load_model(square_obj(dir, "tex.png"));
  ASSERT_EQ(m.num_vertices(), 4);  // the corners the two faces share are welded
  ASSERT_EQ(m.num_faces(), 2);
  const Bounds b = bounds(m.V);
  EXPECT_DOUBLE_EQ(b.max.x(), 0.010);
  EXPECT_DOUBLE_EQ(b.max.y(), 0.020);
  ASSERT_TRUE(m.has_uvs());
  ASSERT_EQ(m.materials.size() > 0, true);
  const Material& mat = m.materials[static_cast<size_t>(m.face_material[0])];
  EXPECT_EQ(mat.name, "skin");
  EXPECT_DOUBLE_EQ(mat.diffuse_rgb.y(), 0.25);
  ASSERT_GE(mat.texture, 0);
  const Image& t = m.textures[static_cast<size_t>(mat.texture)];
  EXPECT_EQ(t.width, 8);
  EXPECT_EQ(t.height, 4);
  EXPECT_EQ(t.rgb, checker(8, 4).rgb);  // PNG is lossless, channels not swapped
  // Every face corner's UV equals the corner's position / size (the file's mapping).
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector3d p = m.V.row(m.F(f, c));
      EXPECT_NEAR(m.UV(m.FUV(f, c), 0), p.x() / 0.010, 1e-7);
      EXPECT_NEAR(m.UV(m.FUV(f, c), 1), p.y() / 0.020, 1e-7);
    }
}

TEST(MeshIo, ObjRoundTripKeepsPositionsUvsAndFacesExactly) {
  const auto dir = temp_dir();
  // Values a float holds exactly survive OBJ write -> read bit for bit (assimp reads floats).
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 0.0125, 0, 0.001, 0.0125, 0.0375, -0.0005, 0, 0.0375, 0.25;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    for (int k = 0; k < 3; ++k) m.V(i, k) = static_cast<float>(m.V(i, k) * 1e3) * 1e-3;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  m.UV.resize(5, 2);
  m.UV << 0.1f, 0.2f, 0.3337f, 0.9f, 1.0f, 0.0f, 0.000123f, 0.5f, 0.75f, 0.3f;
  m.FUV.resize(2, 3);
  m.FUV << 0, 1, 2, 3, 2, 4;  // a seam: vertex 0 and 2 carry different UVs on the two faces
  write_obj(m, (dir / "rt.obj").string());
  const Mesh r = load_model((dir / "rt.obj").string());
  ASSERT_EQ(r.num_vertices(), 4);
  ASSERT_EQ(r.num_faces(), 2);
  ASSERT_TRUE(r.has_uvs());
  // Face order and vertex order may differ: compare per face corner.
  for (int f = 0; f < 2; ++f) {
    // Find the matching face by its first corner's position.
    int g = -1;
    for (int k = 0; k < 2; ++k)
      if ((r.V.row(r.F(k, 0)) - m.V.row(m.F(f, 0))).norm() == 0 && (r.V.row(r.F(k, 1)) - m.V.row(m.F(f, 1))).norm() == 0)
        g = k;
    ASSERT_GE(g, 0) << "face " << f << " not found";
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) EXPECT_EQ(static_cast<float>(r.V(r.F(g, c), k) * 1e3), static_cast<float>(m.V(m.F(f, c), k) * 1e3));
      EXPECT_EQ(r.UV(r.FUV(g, c), 0), m.UV(m.FUV(f, c), 0)) << "u of face " << f << " corner " << c;
      EXPECT_EQ(r.UV(r.FUV(g, c), 1), m.UV(m.FUV(f, c), 1)) << "v of face " << f << " corner " << c;
    }
  }
}

TEST(MeshIo, ObjWithTextureReferenceLoadsTheTextureBack) {
  const auto dir = temp_dir();
  write_png(checker(5, 7), (dir / "print.png").string());
  Mesh m = make_pyramid_mold(0.1, 0.04);
  m.UV = m.V.leftCols(2).array() * 10 + 0.5;
  m.FUV = m.F;
  write_obj(m, (dir / "formed.obj").string(), {.texture_path = "print.png"});
  const Mesh r = load_model((dir / "formed.obj").string());
  ASSERT_EQ(r.textures.size(), 1u);
  EXPECT_EQ(r.textures[0].width, 5);
  EXPECT_EQ(r.textures[0].height, 7);
  EXPECT_EQ(r.materials[static_cast<size_t>(r.face_material[0])].texture, 0);
}

TEST(MeshIo, StlBinaryRoundTrip) {
  const auto dir = temp_dir();
  const Mesh m = make_hemisphere_mold(0.05, 16, 5);
  write_stl(m, (dir / "h.stl").string());
  EXPECT_EQ(fs::file_size(dir / "h.stl"), 84u + 50u * static_cast<unsigned>(m.num_faces()));
  const Mesh r = load_model((dir / "h.stl").string());
  EXPECT_EQ(r.num_vertices(), m.num_vertices());  // STL has no sharing: welding restores it
  EXPECT_EQ(r.num_faces(), m.num_faces());
  // Same triangles (float precision in the file): every face's corners match in order.
  for (int f = 0; f < m.num_faces(); ++f)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR((r.V.row(r.F(f, c)) - m.V.row(m.F(f, c))).norm(), 0.0, 1e-8) << "face " << f;
}

TEST(MeshIo, FormatConventions) {
  EXPECT_EQ(format_convention("a.obj").file_unit_m, 1e-3);
  EXPECT_EQ(format_convention("a.STL").up_axis, 'z');
  EXPECT_EQ(format_convention("a.dae").file_unit_m, 1.0);
  EXPECT_EQ(format_convention("a.glb").up_axis, 'y');
}

TEST(MeshIo, ColladaDuckLoadsWithItsTgaTexture) {
  if (!fs::exists(kDuck)) GTEST_SKIP() << kDuck << " absent (Debian package assimp-testmodels)";
  const Mesh m = load_model(kDuck);
  EXPECT_GT(m.num_faces(), 4000);
  ASSERT_TRUE(m.has_uvs());
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_EQ(m.textures[0].width, 512);
  EXPECT_EQ(m.textures[0].height, 512);
  EXPECT_NE(m.textures[0].source_path.find("duckCM.tga"), std::string::npos);
  // The duck's <unit meter="0.01"/> is applied: it is about 1.6 m long, y up, standing on y = 0.
  const Bounds b = bounds(m.V);
  EXPECT_GT(b.size().maxCoeff(), 1.0);
  EXPECT_LT(b.size().maxCoeff(), 3.0);
  EXPECT_NEAR(b.min.y(), 0.0, 0.2);
  // Not a constant-colour image.
  int distinct = 0;
  for (size_t i = 3; i < m.textures[0].rgb.size(); i += 3 * 97) distinct += m.textures[0].rgb[i] != m.textures[0].rgb[0];
  EXPECT_GT(distinct, 10);
}

TEST(MeshIo, GltfBinaryEmbeddedTexture) {
  const char* glb = "/usr/share/assimp/models/glTF2/BoxTextured-glTF-Binary/BoxTextured.glb";
  if (!fs::exists(glb)) GTEST_SKIP() << glb << " absent (Debian package assimp-testmodels)";
  const Mesh m = load_model(glb);
  EXPECT_EQ(m.num_faces(), 12);
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_GT(m.textures[0].width, 0);
  EXPECT_TRUE(m.has_uvs());
}

TEST(MeshIo, MissingTextureIsKeptAsAnErrorOnTheMaterial) {
  const auto dir = temp_dir();
  const Mesh m = load_model(square_obj(dir, "nowhere.png"));
  ASSERT_FALSE(m.materials.empty());
  const Material& mat = m.materials[static_cast<size_t>(m.face_material[0])];
  EXPECT_EQ(mat.texture, -1);
  EXPECT_EQ(mat.texture_path, "nowhere.png");
  EXPECT_NE(mat.texture_error.find("nowhere.png"), std::string::npos);
  EXPECT_TRUE(m.textures.empty());
}

TEST(MeshIo, UnreadableTextureIsKeptAsAnErrorOnTheMaterial) {
  const auto dir = temp_dir();
  write_text(dir / "broken.png", "this is not a PNG");
  const Mesh m = load_model(square_obj(dir, "broken.png"));
  const Material& mat = m.materials[static_cast<size_t>(m.face_material[0])];
  EXPECT_EQ(mat.texture, -1);
  EXPECT_NE(mat.texture_error.find("cannot read"), std::string::npos) << mat.texture_error;
}

TEST(MeshIo, MissingFileNamesTheFile) {
  expect_error_mentions([] { load_model("/nonexistent/model.obj"); }, "/nonexistent/model.obj", "not found");
}

TEST(MeshIo, EmptyFileIsAnError) {
  const auto dir = temp_dir();
  const auto p = write_text(dir / "empty.obj", "");
  expect_error_mentions([&] { load_model(p); }, p, "empty");
}

TEST(MeshIo, UnsupportedExtensionIsAnError) {
  const auto dir = temp_dir();
  const auto p = write_text(dir / "model.xyz", "1 2 3\n");
  expect_error_mentions([&] { load_model(p); }, p, "not a model format");
}

TEST(MeshIo, GarbageIsAnError) {
  const auto dir = temp_dir();
  const auto p = write_text(dir / "garbage.stl", "garbage");
  expect_error_mentions([&] { load_model(p); }, p, "cannot read");
}

TEST(MeshIo, ObjIndexOutOfRangeNamesTheIndex) {
  const auto dir = temp_dir();
  const auto p = write_text(dir / "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 7\nf 1 9 3\n");
  expect_error_mentions([&] { load_model(p); }, p, "2 faces reference a missing vertex (e.g. vertex 7 on line 5");
}

TEST(MeshIo, FolderIsAnError) {
  const auto dir = temp_dir();
  expect_error_mentions([&] { load_model(dir.string()); }, dir.string(), "folder");
}

TEST(ImageIo, PngRoundTripAndTgaThroughStb) {
  const auto dir = temp_dir();
  const Image img = checker(6, 3);
  write_png(img, (dir / "a.png").string());
  const Image back = load_image((dir / "a.png").string());
  EXPECT_EQ(back.width, 6);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.rgb, img.rgb);
  // An uncompressed 2x1 TGA (OpenCV 4.6 cannot read TGA): pixels stored BGR, bottom-up.
  std::string tga(18, '\0');
  tga[2] = 2;  // true colour
  tga[12] = 2;
  tga[14] = 1;
  tga[16] = 24;
  tga += std::string("\x01\x02\x03\x04\x05\x06", 6);
  write_text(dir / "t.tga", tga);
  const Image t = load_image((dir / "t.tga").string());
  ASSERT_EQ(t.width, 2);
  ASSERT_EQ(t.height, 1);
  EXPECT_EQ(t.rgb, (std::vector<std::uint8_t>{3, 2, 1, 6, 5, 4}));
}

TEST(ImageIo, ErrorsNameThePath) {
  const auto dir = temp_dir();
  expect_error_mentions([&] { load_image((dir / "none.png").string()); }, "none.png", "not found");
  write_text(dir / "bad.jpg", "nope");
  expect_error_mentions([&] { load_image((dir / "bad.jpg").string()); }, "bad.jpg", "cannot read");
  expect_error_mentions([&] { write_png(Image{}, (dir / "e.png").string()); }, "e.png", "empty");
  expect_error_mentions([&] { write_png(checker(2, 2), (dir / "no/such/dir/x.png").string()); }, "x.png", "cannot write");
}

TEST(ImageIo, SampleBilinearAgainstHandValues) {
  // 2x2 image: top row (v = 1 side) red, green; bottom row blue, white.
  Image img;
  img.width = 2;
  img.height = 2;
  img.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  // Pixel centres: u = 0.25 / 0.75, v = 0.75 (top) / 0.25 (bottom).
  EXPECT_TRUE(img.sample_bilinear(0.25, 0.75).isApprox(Eigen::Vector3d(1, 0, 0)));
  EXPECT_TRUE(img.sample_bilinear(0.75, 0.75).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE(img.sample_bilinear(0.25, 0.25).isApprox(Eigen::Vector3d(0, 0, 1)));
  // Centre: mean of the four: (1+0+0+1, 0+1+0+1, 0+0+1+1) / 4.
  EXPECT_TRUE(img.sample_bilinear(0.5, 0.5).isApprox(Eigen::Vector3d(0.5, 0.5, 0.5)));
  // Halfway between red and green on the top row.
  EXPECT_TRUE(img.sample_bilinear(0.5, 0.75).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
  // A quarter of the way from the top-left centre towards the bottom: 0.75 red + 0.25 blue.
  EXPECT_TRUE(img.sample_bilinear(0.25, 0.625).isApprox(Eigen::Vector3d(0.75, 0, 0.25)));
  // Wrapping: u = 1.25 is u = 0.25.
  EXPECT_TRUE(img.sample_bilinear(1.25, 0.75).isApprox(Eigen::Vector3d(1, 0, 0)));
  // At u = 0 the left and right columns blend (the texture repeats).
  EXPECT_TRUE(img.sample_bilinear(0.0, 0.75).isApprox(Eigen::Vector3d(0.5, 0.5, 0)));
}
