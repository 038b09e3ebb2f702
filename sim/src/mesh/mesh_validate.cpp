// validate_mesh: each check counts its items, keeps the first as the example, and becomes
// one Defect. The checks that need geometry skip faces already reported as broken.
#include "tf/sim/mesh/mesh_validate.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

namespace tf::sim {
namespace {

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(4);
  s << metres * 1e3 << " mm";
  return s.str();
}

std::string vec_mm(const Eigen::Vector3d& x) {
  std::ostringstream s;
  s.precision(5);
  s << "(" << x.x() * 1e3 << ", " << x.y() * 1e3 << ", " << x.z() * 1e3 << ") mm";
  return s.str();
}

struct Collector {
  std::string file;
  std::vector<Defect> out;
  void add(DefectKind k, Severity s, long count, const std::string& text) {
    out.push_back({k, s, count, file + ": " + text});
  }
};

const char* plural(long n, const char* one, const char* many) { return n == 1 ? one : many; }

bool face_indices_ok(const Mesh& m, Eigen::Index f) {
  for (int c = 0; c < 3; ++c)
    if (m.F(f, c) < 0 || m.F(f, c) >= m.V.rows()) return false;
  return true;
}

void check_references(const Mesh& m, Collector& c) {
  long bad_v = 0, bad_uv = 0, bad_mat = 0;
  std::string ex_v, ex_uv, ex_mat;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    if (!face_indices_ok(m, f)) {
      if (bad_v++ == 0) {
        int idx = m.F(f, 0);
        for (int k = 0; k < 3; ++k)
          if (m.F(f, k) < 0 || m.F(f, k) >= m.V.rows()) idx = m.F(f, k);
        ex_v = "face " + std::to_string(f) + " references vertex " + std::to_string(idx);
      }
    }
    if (m.FUV.rows() == m.F.rows()) {
      for (int k = 0; k < 3; ++k) {
        const int t = m.FUV(f, k);
        if (t < -1 || t >= m.UV.rows()) {
          if (bad_uv++ == 0) ex_uv = "face " + std::to_string(f) + " references UV " + std::to_string(t);
          break;
        }
      }
    }
    if (m.face_material.size() == m.F.rows()) {
      const int mi = m.face_material[f];
      if (mi < -1 || mi >= static_cast<int>(m.materials.size()))
        if (bad_mat++ == 0) ex_mat = "face " + std::to_string(f) + " uses material " + std::to_string(mi);
    }
  }
  if (bad_v)
    c.add(DefectKind::kMissingVertex, Severity::kError, bad_v,
          std::to_string(bad_v) + plural(bad_v, " face references", " faces reference") + " missing vertices, e.g. " +
              ex_v + " of " + std::to_string(m.V.rows()) + "; the file is corrupt: re-export the model");
  if (bad_uv)
    c.add(DefectKind::kMissingTexCoord, Severity::kError, bad_uv,
          std::to_string(bad_uv) + plural(bad_uv, " face references", " faces reference") +
              " missing texture coordinates, e.g. " + ex_uv + " of " + std::to_string(m.UV.rows()) +
              "; re-export the model with its UVs");
  if (bad_mat)
    c.add(DefectKind::kMissingMaterial, Severity::kError, bad_mat,
          std::to_string(bad_mat) + plural(bad_mat, " face uses", " faces use") + " a missing material, e.g. " + ex_mat +
              " of " + std::to_string(m.materials.size()) + "; re-export the model with its materials");
}

void check_finite(const Mesh& m, Collector& c) {
  long bad = 0;
  std::string ex;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    if (!m.V.row(i).allFinite() && bad++ == 0) {
      std::ostringstream s;
      s << "vertex " << i << " = (" << m.V(i, 0) * 1e3 << ", " << m.V(i, 1) * 1e3 << ", " << m.V(i, 2) * 1e3 << ") mm";
      ex = s.str();
    }
  long bad_uv = 0;
  for (Eigen::Index i = 0; i < m.UV.rows(); ++i)
    if (!m.UV.row(i).allFinite() && bad_uv++ == 0 && ex.empty()) ex = "UV " + std::to_string(i);
  if (bad + bad_uv)
    c.add(DefectKind::kNonFiniteCoordinate, Severity::kError, bad + bad_uv,
          std::to_string(bad) + plural(bad, " vertex", " vertices") + " and " + std::to_string(bad_uv) +
              " UVs are NaN or infinite, e.g. " + ex + "; fix the model in its editor or re-export it");
}

void check_textures(const Mesh& m, Collector& c) {
  long bad = 0;
  std::string ex;
  for (size_t i = 0; i < m.materials.size(); ++i) {
    const Material& mat = m.materials[i];
    if (mat.texture_error.empty()) continue;
    if (bad++ == 0)
      ex = "material '" + mat.name + "' names texture '" + mat.texture_path + "': " + mat.texture_error;
  }
  if (bad)
    c.add(DefectKind::kUnreadableTexture, Severity::kWarning, bad,
          std::to_string(bad) + plural(bad, " material has a texture", " materials have textures") +
              " that cannot be loaded, e.g. " + ex +
              "; put the image beside the model (paths are relative to the model file) or fix the path in the "
              "material file; without it the print image shows the plain material colour");
}

bool face_textured(const Mesh& m, Eigen::Index f) {
  if (m.face_material.size() != m.F.rows()) return false;
  const int mi = m.face_material[f];
  if (mi < 0 || mi >= static_cast<int>(m.materials.size())) return false;
  return !m.materials[static_cast<size_t>(mi)].texture_path.empty();
}

void check_uvs(const Mesh& m, Collector& c) {
  long without = 0, textured_without = 0;
  Eigen::Index ex = -1;
  const bool fuv = m.FUV.rows() == m.F.rows() && m.UV.rows() > 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const bool has = fuv && m.FUV(f, 0) >= 0 && m.FUV(f, 1) >= 0 && m.FUV(f, 2) >= 0;
    if (has) continue;
    ++without;
    if (face_textured(m, f)) {
      if (textured_without++ == 0) ex = f;
    } else if (ex < 0 && textured_without == 0 && without == 1) {
      ex = f;
    }
  }
  if (!without) return;
  const bool any_texture = !m.textures.empty() ||
                           std::any_of(m.materials.begin(), m.materials.end(), [](auto& x) { return !x.texture_path.empty(); });
  if (without == m.F.rows() && !any_texture) {
    c.add(DefectKind::kFacesWithoutUVs, Severity::kInfo, without,
          "the model has no texture coordinates and no texture (" + std::to_string(without) +
              " faces): fine for a mold; for a textured replica export it with UVs and its texture");
    return;
  }
  c.add(DefectKind::kFacesWithoutUVs, Severity::kWarning, without,
        std::to_string(without) + " of " + std::to_string(m.F.rows()) + plural(without, " face has", " faces have") +
            " no texture coordinates (" + std::to_string(textured_without) + " of them with a textured material), e.g. face " +
            std::to_string(ex) + "; they print in the plain material colour: unwrap them (UV-map) and re-export");
}

void check_geometry(const Mesh& m, const ValidateOptions& opt, Collector& c) {
  const Bounds b = bounds(m.V);
  double diag = 0;
  if (m.V.allFinite()) diag = b.size().norm();
  const double area_eps = opt.degenerate_area_rel * diag * diag;
  long degenerate = 0;
  std::string ex_deg;
  // Directed edge (a -> b) keyed as 64 bits; undirected counts and direction counts.
  struct EdgeUse { int faces = 0; int forward = 0; int first_face = -1; };
  std::unordered_map<std::uint64_t, EdgeUse> edges;
  edges.reserve(static_cast<size_t>(m.F.rows()) * 2);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    if (!face_indices_ok(m, f)) continue;
    const int i0 = m.F(f, 0), i1 = m.F(f, 1), i2 = m.F(f, 2);
    const bool finite = m.V.row(i0).allFinite() && m.V.row(i1).allFinite() && m.V.row(i2).allFinite();
    const bool repeated = i0 == i1 || i1 == i2 || i0 == i2;
    double area = 0;
    if (finite && !repeated) {
      const Eigen::Vector3d a = m.V.row(i0), bb = m.V.row(i1), cc = m.V.row(i2);
      area = 0.5 * (bb - a).cross(cc - a).norm();
    }
    if (repeated || (finite && area <= area_eps)) {
      if (degenerate++ == 0) {
        std::ostringstream s;
        s << "face " << f << " (vertices " << i0 << ", " << i1 << ", " << i2 << ")";
        if (repeated) s << " repeats a vertex";
        else s << " has area " << area * 1e6 << " mm^2";
        ex_deg = s.str();
      }
      if (repeated) continue;  // an edge from a vertex to itself is no edge
    }
    const int idx[3] = {i0, i1, i2};
    for (int k = 0; k < 3; ++k) {
      const int a = idx[k], bv = idx[(k + 1) % 3];
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, bv)) << 32) | static_cast<std::uint32_t>(std::max(a, bv));
      EdgeUse& e = edges[key];
      if (e.faces == 0) e.first_face = static_cast<int>(f);
      ++e.faces;
      if (a < bv) ++e.forward;
    }
  }
  if (degenerate)
    c.add(DefectKind::kDegenerateFace, Severity::kWarning, degenerate,
          std::to_string(degenerate) + plural(degenerate, " face is", " faces are") + " degenerate (zero or near-zero area), e.g. " +
              ex_deg + "; remove them in the modelling tool (merge by distance / remove doubles)");
  long nonmanifold = 0, boundary = 0, flipped = 0;
  std::string ex_nm, ex_bd, ex_fl;
  auto edge_text = [&](std::uint64_t key, const EdgeUse& e) {
    const int a = static_cast<int>(key >> 32), bv = static_cast<int>(key & 0xffffffffu);
    return "edge " + std::to_string(a) + "-" + std::to_string(bv) + " at " +
           vec_mm(0.5 * (m.V.row(a) + m.V.row(bv)).transpose()) + " (face " + std::to_string(e.first_face) + ")";
  };
  for (const auto& [key, e] : edges) {
    if (e.faces > 2 && nonmanifold++ == 0) ex_nm = edge_text(key, e) + " is shared by " + std::to_string(e.faces) + " faces";
    if (e.faces == 1 && boundary++ == 0) ex_bd = edge_text(key, e);
    if (e.faces == 2 && e.forward != 1 && flipped++ == 0) ex_fl = edge_text(key, e);
  }
  if (nonmanifold)
    c.add(DefectKind::kNonManifoldEdge, Severity::kWarning, nonmanifold,
          std::to_string(nonmanifold) + plural(nonmanifold, " edge is", " edges are") +
              " non-manifold (more than two faces meet), e.g. " + ex_nm +
              "; the mold boolean needs a manifold surface: separate or merge the touching parts");
  if (flipped)
    c.add(DefectKind::kInconsistentWinding, Severity::kWarning, flipped,
          std::to_string(flipped) + plural(flipped, " edge joins faces", " edges join faces") +
              " of opposite orientation, e.g. " + ex_fl + "; recalculate the normals (make them consistent) and re-export");
  if (boundary)
    c.add(DefectKind::kBoundaryEdge, Severity::kInfo, boundary,
          std::to_string(boundary) + plural(boundary, " edge lies", " edges lie") + " on a boundary (the mesh is open), e.g. " +
              ex_bd + "; forming only needs the upper surface, but a cast mold needs a closed mesh: fill the holes");
  if (m.V.allFinite() && m.V.rows() > 0) {
    const double extent = b.size().maxCoeff();
    if (extent < opt.min_extent_m)
      c.add(DefectKind::kUnitsSuspect, Severity::kWarning, 1,
            "the model is only " + mm(extent) + " across: did you export in metres or inches? Files are read as " +
                "millimetres; scale it with --fit-mm N");
    else if (extent > opt.max_extent_m)
      c.add(DefectKind::kUnitsSuspect, Severity::kWarning, 1,
            "the model is " + mm(extent) + " across: did you export in micrometres or another small unit? Files are " +
                "read as millimetres; scale it with --fit-mm N");
  }
}

}  // namespace

std::string_view severity_name(Severity s) {
  switch (s) {
    case Severity::kInfo: return "info";
    case Severity::kWarning: return "warning";
    case Severity::kError: return "error";
  }
  return "?";
}

std::string_view defect_kind_name(DefectKind k) {
  switch (k) {
    case DefectKind::kEmptyMesh: return "empty_mesh";
    case DefectKind::kNonFiniteCoordinate: return "non_finite_coordinate";
    case DefectKind::kMissingVertex: return "missing_vertex";
    case DefectKind::kMissingTexCoord: return "missing_texture_coordinate";
    case DefectKind::kMissingMaterial: return "missing_material";
    case DefectKind::kUnreadableTexture: return "unreadable_texture";
    case DefectKind::kFacesWithoutUVs: return "faces_without_uvs";
    case DefectKind::kDegenerateFace: return "degenerate_face";
    case DefectKind::kNonManifoldEdge: return "non_manifold_edge";
    case DefectKind::kInconsistentWinding: return "inconsistent_winding";
    case DefectKind::kBoundaryEdge: return "boundary_edge";
    case DefectKind::kUnitsSuspect: return "units_suspect";
  }
  return "?";
}

std::vector<Defect> validate_mesh(const Mesh& mesh, const ValidateOptions& options) {
  Collector c{mesh.source_path.empty() ? std::string("<mesh>") : mesh.source_path, {}};
  if (mesh.V.rows() == 0 || mesh.F.rows() == 0) {
    c.add(DefectKind::kEmptyMesh, Severity::kError, 1,
          "the model is empty (" + std::to_string(mesh.V.rows()) + " vertices, " + std::to_string(mesh.F.rows()) +
              " triangles); export the object itself (not an empty scene, points or lines only)");
    check_textures(mesh, c);
    return c.out;
  }
  check_references(mesh, c);
  check_finite(mesh, c);
  check_textures(mesh, c);
  check_uvs(mesh, c);
  check_geometry(mesh, options, c);
  return c.out;
}

bool has_errors(const std::vector<Defect>& defects) {
  for (const auto& d : defects)
    if (d.severity == Severity::kError) return true;
  return false;
}

}  // namespace tf::sim
