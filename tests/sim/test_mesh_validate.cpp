// validate_mesh: each defect class on a small file the test writes, reported once with its
// count, an example and the file's path; clean meshes report nothing of that class.
#include <gtest/gtest.h>

#include <algorithm>

#include "mesh_test_files.hpp"
#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/mesh_validate.hpp"

using namespace tf::sim;
using tf::sim::testing::temp_dir;
using tf::sim::testing::write_text;

namespace {

const Defect* find(const std::vector<Defect>& ds, DefectKind k) {
  const Defect* found = nullptr;
  int n = 0;
  for (const auto& d : ds)
    if (d.kind == k) {
      found = &d;
      ++n;
    }
  EXPECT_LE(n, 1) << "one message per defect class";
  return found;
}

std::string all(const std::vector<Defect>& ds) {
  std::string s;
  for (const auto& d : ds) s += std::string(severity_name(d.severity)) + ": " + d.message + "\n";
  return s;
}

// A closed tetrahedron (outward winding) in millimetres, for files the tests modify.
const std::string kTetVerts = "v 0 0 0\nv 40 0 0\nv 0 40 0\nv 0 0 40\n";
const std::string kTetFaces = "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";

}  // namespace

TEST(MeshValidate, ClosedExampleMoldsAreClean) {
  for (const Mesh& m : {make_pyramid_mold(0.1, 0.04), make_hemisphere_mold(0.05, 48, 12)}) {
    const auto ds = validate_mesh(m);
    EXPECT_FALSE(has_errors(ds)) << all(ds);
    for (auto k : {DefectKind::kBoundaryEdge, DefectKind::kNonManifoldEdge, DefectKind::kInconsistentWinding,
                   DefectKind::kDegenerateFace, DefectKind::kUnitsSuspect})
      EXPECT_EQ(find(ds, k), nullptr) << all(ds);
    // No UVs and no texture: only an info.
    const Defect* uv = find(ds, DefectKind::kFacesWithoutUVs);
    ASSERT_NE(uv, nullptr);
    EXPECT_EQ(uv->severity, Severity::kInfo);
  }
}

TEST(MeshValidate, MissingTextureNamesPathAndMaterial) {
  const auto dir = temp_dir();
  write_text(dir / "m.mtl", "newmtl paint\nmap_Kd textures/gone.png\n");
  const auto p = write_text(dir / "m.obj", "mtllib m.mtl\nusemtl paint\n" + kTetVerts +
                                               "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 2/1 3/2 4/3\nf 3/1 1/2 4/3\n");
  const auto ds = validate_mesh(load_model(p));
  const Defect* d = find(ds, DefectKind::kUnreadableTexture);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->severity, Severity::kWarning);
  EXPECT_EQ(d->count, 1);
  EXPECT_NE(d->message.find(p), std::string::npos) << d->message;
  EXPECT_NE(d->message.find("'paint'"), std::string::npos) << d->message;
  EXPECT_NE(d->message.find("textures/gone.png"), std::string::npos) << d->message;
  EXPECT_FALSE(has_errors(ds));
}

TEST(MeshValidate, FacesWithoutUvsOnATexturedModel) {
  const auto dir = temp_dir();
  write_text(dir / "m.mtl", "newmtl paint\nmap_Kd t.png\n");
  // Object a has UVs, object b (two faces) has none.
  const auto p = write_text(dir / "m.obj", "mtllib m.mtl\nusemtl paint\n" + kTetVerts +
                                               "vt 0 0\nvt 1 0\nvt 0 1\no a\nf 1/1 3/3 2/2\nf 1/1 2/2 4/3\no b\nf 2 3 4\nf 3 1 4\n");
  const auto ds = validate_mesh(load_model(p));
  const Defect* d = find(ds, DefectKind::kFacesWithoutUVs);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->severity, Severity::kWarning);
  EXPECT_EQ(d->count, 2);
  EXPECT_NE(d->message.find("2 of 4 faces"), std::string::npos) << d->message;
}

TEST(MeshValidate, DegenerateFaces) {
  const auto dir = temp_dir();
  // Face 5 repeats a vertex; face 6 is collinear (zero area).
  const auto p = write_text(dir / "d.obj", kTetVerts + "v 20 0 0\n" + kTetFaces + "f 1 1 2\nf 1 5 2\n");
  const auto ds = validate_mesh(load_model(p));
  const Defect* d = find(ds, DefectKind::kDegenerateFace);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->count, 2);
  EXPECT_EQ(d->severity, Severity::kWarning);
  EXPECT_NE(d->message.find(p), std::string::npos);
}

TEST(MeshValidate, NonManifoldEdgeAndOpenMesh) {
  const auto dir = temp_dir();
  // Three triangles share edge 1-2 (fins): one non-manifold edge; their other edges are boundary.
  const auto p = write_text(dir / "nm.obj", "v 0 0 0\nv 10 0 0\nv 5 10 0\nv 5 -10 0\nv 5 0 10\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  const auto ds = validate_mesh(load_model(p));
  const Defect* nm = find(ds, DefectKind::kNonManifoldEdge);
  ASSERT_NE(nm, nullptr) << all(ds);
  EXPECT_EQ(nm->count, 1);
  EXPECT_NE(nm->message.find("shared by 3 faces"), std::string::npos) << nm->message;
  EXPECT_NE(nm->message.find("(5, 0, 0) mm"), std::string::npos) << nm->message;  // the edge's midpoint
  const Defect* bd = find(ds, DefectKind::kBoundaryEdge);
  ASSERT_NE(bd, nullptr);
  EXPECT_EQ(bd->count, 6);
  EXPECT_EQ(bd->severity, Severity::kInfo);
  EXPECT_FALSE(has_errors(ds));
}

TEST(MeshValidate, InconsistentWinding) {
  Mesh m = make_pyramid_mold(0.1, 0.04);
  std::swap(m.F(0, 1), m.F(0, 2));  // one side face flipped: its three edges disagree with the neighbours
  const auto ds = validate_mesh(m);
  const Defect* d = find(ds, DefectKind::kInconsistentWinding);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->count, 3);
}

TEST(MeshValidate, NanCoordinatesAreAnError) {
  const auto dir = temp_dir();
  const auto p = write_text(dir / "nan.obj", "v 0 0 0\nv 40 0 0\nv nan 40 0\nv 0 0 inf\n" + kTetFaces);
  const Mesh m = load_model(p);
  const auto ds = validate_mesh(m);
  const Defect* d = find(ds, DefectKind::kNonFiniteCoordinate);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->severity, Severity::kError);
  EXPECT_EQ(d->count, 2);
  EXPECT_TRUE(has_errors(ds));
  EXPECT_NE(d->message.find(p), std::string::npos);
}

TEST(MeshValidate, FacesReferencingMissingVerticesAreAnError) {
  // A mesh built in code (files with such faces are refused by load_model, see test_mesh_io).
  Mesh m = make_pyramid_mold(0.1, 0.04);
  m.source_path = "built.obj";
  m.F(2, 1) = 17;
  m.F(4, 0) = -3;
  const auto ds = validate_mesh(m);
  const Defect* d = find(ds, DefectKind::kMissingVertex);
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_EQ(d->count, 2);
  EXPECT_NE(d->message.find("built.obj: 2 faces reference missing vertices, e.g. face 2 references vertex 17 of 5"),
            std::string::npos)
      << d->message;
  EXPECT_TRUE(has_errors(ds));
}

TEST(MeshValidate, EmptyMeshIsAnError) {
  const auto dir = temp_dir();
  // Vertices but no faces: assimp reads the points, the mesh has no triangles.
  Mesh m;
  m.source_path = "points.obj";
  m.V.resize(3, 3);
  m.V.setZero();
  const auto ds = validate_mesh(m);
  const Defect* d = find(ds, DefectKind::kEmptyMesh);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->severity, Severity::kError);
  EXPECT_NE(d->message.find("points.obj"), std::string::npos);
  EXPECT_TRUE(has_errors(validate_mesh(Mesh{})));
}

TEST(MeshValidate, UnitsGuessTinyAndHuge) {
  const auto dir = temp_dir();
  // 0.4 mm across: exported in metres? 40 m across: exported in tenths of mm?
  const auto tiny = write_text(dir / "tiny.obj", "v 0 0 0\nv 0.4 0 0\nv 0 0.4 0\nv 0 0 0.4\n" + kTetFaces);
  const auto huge = write_text(dir / "huge.obj", "v 0 0 0\nv 40000 0 0\nv 0 40000 0\nv 0 0 40000\n" + kTetFaces);
  const auto normal = write_text(dir / "ok.obj", kTetVerts + kTetFaces);
  const Defect* t = nullptr;
  const auto dt = validate_mesh(load_model(tiny));
  t = find(dt, DefectKind::kUnitsSuspect);
  ASSERT_NE(t, nullptr);
  EXPECT_NE(t->message.find("0.4 mm across: did you export in metres"), std::string::npos) << t->message;
  const auto dh = validate_mesh(load_model(huge));
  t = find(dh, DefectKind::kUnitsSuspect);
  ASSERT_NE(t, nullptr);
  EXPECT_NE(t->message.find("4e+04 mm across"), std::string::npos) << t->message;
  const auto dn = validate_mesh(load_model(normal));
  EXPECT_EQ(find(dn, DefectKind::kUnitsSuspect), nullptr) << all(dn);
  EXPECT_EQ(find(dn, DefectKind::kBoundaryEdge), nullptr) << all(dn);
}

TEST(MeshValidate, BadUvAndMaterialIndicesAreErrors) {
  Mesh m = make_pyramid_mold(0.1, 0.04);
  m.UV.resize(3, 2);
  m.UV.setZero();
  m.FUV = Faces::Zero(m.F.rows(), 3);
  m.FUV(3, 2) = 3;
  m.materials.resize(1);
  m.face_material = Eigen::VectorXi::Zero(m.F.rows());
  m.face_material[1] = 4;
  const auto ds = validate_mesh(m);
  ASSERT_NE(find(ds, DefectKind::kMissingTexCoord), nullptr) << all(ds);
  ASSERT_NE(find(ds, DefectKind::kMissingMaterial), nullptr) << all(ds);
  EXPECT_TRUE(has_errors(ds));
}
