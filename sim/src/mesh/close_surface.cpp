// Closing open models (close_surface.hpp): boundary loops classified as rim or holes, holes
// filled by CGAL, the rim closed by a skirt to the base plane and a flat bottom triangulated
// by a 2D constrained Delaunay triangulation of the rim's outline.
#include "tf/sim/mesh/close_surface.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SM = CGAL::Surface_mesh<K::Point_3>;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, CGAL::Triangulation_data_structure_2<Vb, Fb>,
                                                       CGAL::Exact_predicates_tag>;

// 0.1 µm: a vertex this close to the base plane lies on it (files are float millimetres).
constexpr double kOnPlane = 1e-7;

std::string what_of(const Mesh& m) { return m.source_path.empty() ? std::string("model") : m.source_path; }

// The mesh as a Surface_mesh with the same vertex and face indices, or false when it is not an
// oriented 2-manifold (add_face refuses a face that would make it non-manifold).
bool build_surface_mesh(const Mesh& m, SM& sm) {
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) sm.add_vertex(K::Point_3(m.V(i, 0), m.V(i, 1), m.V(i, 2)));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const SM::Vertex_index a(m.F(f, 0)), b(m.F(f, 1)), c(m.F(f, 2));
    if (a == b || b == c || a == c) return false;
    if (sm.add_face(a, b, c) == SM::null_face()) return false;
  }
  return true;
}

// CGAL's hole filling on the border cycle at h; the new triangles (vertex indices), none when
// it failed.
std::vector<Eigen::Vector3i> fill_hole(SM& sm, SM::Halfedge_index h) {
  std::vector<SM::Face_index> nf;
  PMP::triangulate_hole(sm, h, std::back_inserter(nf));
  std::vector<Eigen::Vector3i> out;
  for (SM::Face_index f : nf) {
    Eigen::Vector3i t;
    int k = 0;
    for (SM::Vertex_index v : CGAL::vertices_around_face(sm.halfedge(f), sm)) t[k++] = static_cast<int>(v.idx());
    out.push_back(t);
  }
  return out;
}

// The loop's vertices in border-halfedge order (a border halfedge runs against its face).
std::vector<int> loop_vertices(const SM& sm, SM::Halfedge_index h) {
  std::vector<int> v;
  for (SM::Halfedge_index hh : CGAL::halfedges_around_face(h, sm)) v.push_back(static_cast<int>(sm.source(hh).idx()));
  return v;
}

double signed_xy_area(const Mesh& m, const std::vector<int>& loop) {
  double a = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const int p = loop[i], q = loop[(i + 1) % loop.size()];
    a += m.V(p, 0) * m.V(q, 1) - m.V(q, 0) * m.V(p, 1);
  }
  return 0.5 * a;
}

// The model seen from above: the larger of the up- and down-facing projected areas (an open
// surface may be oriented either way).
double top_view_area(const Mesh& m) {
  double up = 0, down = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)), p1 = m.V.row(m.F(f, 1)), p2 = m.V.row(m.F(f, 2));
    const double nz = 0.5 * (p1 - p0).cross(p2 - p0).z();
    (nz > 0 ? up : down) += std::abs(nz);
  }
  return std::max(up, down);
}

// Appends faces (and vertices) to `out`; new faces get no UVs and the first material.
void append_faces(Mesh& out, const std::vector<Eigen::Vector3i>& faces) {
  const Eigen::Index n0 = out.F.rows();
  out.F.conservativeResize(n0 + static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) out.F.row(n0 + static_cast<Eigen::Index>(i)) = faces[i].transpose();
  if (out.FUV.rows() == n0 && n0 > 0) {
    out.FUV.conservativeResize(out.F.rows(), 3);
    out.FUV.bottomRows(out.F.rows() - n0).setConstant(-1);
  }
  if (out.face_material.size() == n0 && n0 > 0) {
    out.face_material.conservativeResize(out.F.rows());
    out.face_material.tail(out.F.rows() - n0).setZero();
  }
}

struct RimResult {
  bool ok = false;
  std::string why;
  double lifted_m = 0;
};

// Skirt from the rim straight down to z = base_z and a flat bottom. `loop` is in border order
// (see loop_vertices): a skirt quad over border edge s -> t is s, t, t', s', and the bottom
// runs along the loop in the same order, so its triangles wind like the loop seen from above.
RimResult close_rim(Mesh& out, const std::vector<int>& loop, double base_z) {
  RimResult r;
  const int n = static_cast<int>(loop.size());
  // The outline must be a simple polygon seen from above, or the skirt folds onto itself.
  CGAL::Polygon_2<K> outline;
  for (int v : loop) outline.push_back(K::Point_2(out.V(v, 0), out.V(v, 1)));
  if (!outline.is_simple()) {
    r.why = "its rim seen from above crosses or doubles back on itself, so no skirt straight down can close it";
    return r;
  }
  std::vector<int> foot(n);
  Eigen::Index nv = out.V.rows();
  std::vector<Eigen::Vector3d> added;
  for (int i = 0; i < n; ++i) {
    const int v = loop[i];
    if (std::abs(out.V(v, 2) - base_z) <= kOnPlane) {
      foot[i] = v;
    } else {
      foot[i] = static_cast<int>(nv++);
      added.emplace_back(out.V(v, 0), out.V(v, 1), base_z);
    }
  }
  const Eigen::Index nv0 = out.V.rows();
  out.V.conservativeResize(nv, 3);
  for (size_t i = 0; i < added.size(); ++i) out.V.row(nv0 + static_cast<Eigen::Index>(i)) = added[i].transpose();

  std::vector<Eigen::Vector3i> faces;
  for (int i = 0; i < n; ++i) {
    const int s = loop[i], t = loop[(i + 1) % n], s1 = foot[i], t1 = foot[(i + 1) % n];
    if (t1 != t) faces.emplace_back(s, t, t1);
    if (s1 != s) faces.emplace_back(s, t1, s1);
  }
  // The bottom: the outline triangulated with its edges as constraints, the faces inside kept.
  CDT cdt;
  std::vector<CDT::Vertex_handle> vh(n);
  for (int i = 0; i < n; ++i) {
    vh[i] = cdt.insert(outline[i]);
    vh[i]->info() = foot[i];
  }
  for (int i = 0; i < n; ++i) cdt.insert_constraint(vh[i], vh[(i + 1) % n]);
  if (static_cast<int>(cdt.number_of_vertices()) != n) {
    r.why = "its rim seen from above passes twice through one point";
    return r;
  }
  const bool ccw = outline.orientation() == CGAL::COUNTERCLOCKWISE;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    const K::Point_2 c = CGAL::centroid(f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point());
    if (outline.bounded_side(c) != CGAL::ON_BOUNDED_SIDE) continue;
    // CDT faces are counter-clockwise; the bottom winds like the loop.
    const int a = f->vertex(0)->info(), b = f->vertex(1)->info(), d = f->vertex(2)->info();
    faces.emplace_back(ccw ? Eigen::Vector3i(a, b, d) : Eigen::Vector3i(a, d, b));
  }
  append_faces(out, faces);
  r.ok = true;
  return r;
}

// The faces over only the vertices they use (CGAL's volume tests need no isolated vertices).
Mesh used_part(const Mesh& m) {
  std::vector<int> map(static_cast<size_t>(m.V.rows()), -1);
  int n = 0;
  Mesh out;
  out.F = m.F;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int& i = map[static_cast<size_t>(m.F(f, k))];
      if (i < 0) i = n++;
      out.F(f, k) = i;
    }
  out.V.resize(n, 3);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v)
    if (map[static_cast<size_t>(v)] >= 0) out.V.row(map[static_cast<size_t>(v)]) = m.V.row(v);
  return out;
}

// Closed, free of self-intersections and bounding a volume, or the first thing that is not.
std::string solid_problem(const Mesh& mesh) {
  SM sm;
  const Mesh m = used_part(mesh);
  if (!build_surface_mesh(m, sm)) return "the closed surface is not manifold";
  if (!CGAL::is_closed(sm)) return "the surface is still open";
  if (PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm)) return "the closing cuts through the surface";
  if (!PMP::does_bound_a_volume(sm)) return "the closed surface does not bound a volume";
  return "";
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    v += m.V.row(m.F(f, 0)).dot(m.V.row(m.F(f, 1)).cross(m.V.row(m.F(f, 2))));
  return v / 6.0;
}

void flip_faces(Mesh& m) {
  m.F.col(1).swap(m.F.col(2));
  if (m.FUV.rows() == m.F.rows()) m.FUV.col(1).swap(m.FUV.col(2));
}

}  // namespace

std::string_view surface_kind_name(SurfaceKind k) {
  switch (k) {
    case SurfaceKind::kClosed: return "closed";
    case SurfaceKind::kHoles: return "holes";
    case SurfaceKind::kRim: return "rim";
    case SurfaceKind::kNonManifold: return "non_manifold";
    case SurfaceKind::kRefused: return "refused";
  }
  return "unknown";
}

SurfaceClosing close_open_surface(const Mesh& placed, const CloseSurfaceOptions& o) {
  SurfaceClosing c;
  c.mesh = placed;
  c.input_faces = placed.num_faces();
  const std::string what = what_of(placed);
  if (placed.V.rows() == 0 || placed.F.rows() == 0) throw Error(what + ": the model has no faces");
  if (placed.F.minCoeff() < 0 || placed.F.maxCoeff() >= placed.V.rows())
    throw Error(what + ": faces reference missing vertices; re-export the model");

  SM sm;
  if (!build_surface_mesh(placed, sm)) {
    c.kind = SurfaceKind::kNonManifold;
    c.message = "not an oriented manifold surface (edges shared by more than two faces, or faces wound against "
                "their neighbours): the mold's repair splits and reorients it";
    return c;
  }
  std::vector<SM::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(sm, std::back_inserter(cycles));
  c.boundary_loops = static_cast<int>(cycles.size());
  for (SM::Edge_index e : sm.edges()) c.border_edges += sm.is_border(e) ? 1 : 0;
  if (cycles.empty()) {
    c.kind = SurfaceKind::kClosed;
    c.message = "closed";
    return c;
  }

  // Rims: loops whose outline encloses most of the model seen from above.
  const double shadow = top_view_area(placed);
  std::vector<std::vector<int>> loops;
  int rim = -1, rims = 0;
  for (size_t i = 0; i < cycles.size(); ++i) {
    loops.push_back(loop_vertices(sm, cycles[i]));
    if (std::abs(signed_xy_area(placed, loops.back())) >= o.rim_area_fraction * shadow) {
      ++rims;
      if (rim < 0 || loops.back().size() > loops[static_cast<size_t>(rim)].size()) rim = static_cast<int>(i);
    }
  }
  auto refuse = [&](const std::string& why, const std::string& todo) {
    c.kind = SurfaceKind::kRefused;
    c.mesh = placed;
    c.message = what + ": the surface is open and cannot be closed: " + why + "; " + todo;
    return c;
  };
  if (rims > 1) {
    return refuse(std::to_string(rims) + " boundary loops each enclose more than half of the model seen from above "
                  "(a tube or a sheet open on two sides)",
                  "close all but one of them in a modeller, or cut the model so one rim remains");
  }
  // A rim no hole filling may close (a cap across it) unless the skirt fails and it is small.
  for (size_t i = 0; i < loops.size(); ++i) {
    if (static_cast<int>(i) == rim) continue;
    if (static_cast<int>(loops[i].size()) > o.max_hole_edges) {
      return refuse("a hole with " + std::to_string(loops[i].size()) + " border edges (more than " +
                        std::to_string(o.max_hole_edges) + " are not filled automatically)",
                    "close it in a modeller");
    }
  }

  // Fill the holes first (on the Surface_mesh, whose indices are the mesh's), then the rim.
  std::vector<Eigen::Vector3i> filled;
  for (size_t i = 0; i < cycles.size(); ++i) {
    if (static_cast<int>(i) == rim) continue;
    const std::vector<Eigen::Vector3i> nf = fill_hole(sm, cycles[i]);
    if (nf.empty()) return refuse("CGAL could not fill a hole of " + std::to_string(loops[i].size()) + " edges",
                                  "close it in a modeller");
    filled.insert(filled.end(), nf.begin(), nf.end());
    ++c.holes_filled;
    c.hole_edges_filled += static_cast<int>(loops[i].size());
  }
  append_faces(c.mesh, filled);

  std::ostringstream msg;
  if (c.holes_filled > 0) {
    msg << "filled " << c.holes_filled << (c.holes_filled == 1 ? " hole" : " holes") << " (" << c.hole_edges_filled
        << " border edges)";
  }
  c.kind = SurfaceKind::kHoles;
  if (rim >= 0) {
    const std::vector<int>& loop = loops[static_cast<size_t>(rim)];
    double zmin = std::numeric_limits<double>::infinity();  // of the vertices in use
    for (Eigen::Index f = 0; f < c.mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) zmin = std::min(zmin, c.mesh.V(c.mesh.F(f, k), 2));
    std::vector<char> on_rim(static_cast<size_t>(c.mesh.V.rows()), 0);
    for (int v : loop) on_rim[static_cast<size_t>(v)] = 1;
    bool touches = false;  // does the surface reach the base plane away from its rim?
    for (Eigen::Index f = 0; f < c.mesh.F.rows() && !touches; ++f)
      for (int k = 0; k < 3; ++k) {
        const int v = c.mesh.F(f, k);
        touches |= !on_rim[static_cast<size_t>(v)] && c.mesh.V(v, 2) <= zmin + kOnPlane;
      }
    const double base_z = touches ? zmin - o.plinth_mm * 1e-3 : zmin;
    Mesh with_rim = c.mesh;
    const RimResult rr = close_rim(with_rim, loop, base_z);
    std::string problem = rr.ok ? "" : rr.why;
    if (rr.ok) {
      if (signed_volume(with_rim) < 0) flip_faces(with_rim);
      problem = solid_problem(with_rim);
    }
    if (problem.empty()) {
      c.kind = SurfaceKind::kRim;
      c.rim_edges = static_cast<int>(loop.size());
      c.mesh = std::move(with_rim);
      if (base_z < zmin) {
        c.lifted_m = zmin - base_z;
        c.mesh.V.col(2).array() += c.lifted_m;
      }
      std::ostringstream rs;
      rs << "closed its rim (" << loop.size() << " edges, a relief, terrain or front scan) by a skirt straight down to "
         << "the base plane and a flat bottom";
      if (touches) rs << ", " << o.plinth_mm << " mm below its lowest point because the surface reaches the base plane inside the rim";
      msg << (c.holes_filled > 0 ? "; " : "") << rs.str();
    } else if (static_cast<int>(loop.size()) <= o.max_hole_edges) {
      // A skirt down from a rim the surface hangs below (an open box's top) cuts through it;
      // a small such loop is a hole after all.
      const std::vector<Eigen::Vector3i> cap = fill_hole(sm, cycles[static_cast<size_t>(rim)]);
      if (cap.empty()) return refuse("CGAL could not fill its " + std::to_string(loop.size()) + "-edge opening", "close it in a modeller");
      append_faces(c.mesh, cap);
      ++c.holes_filled;
      c.hole_edges_filled += static_cast<int>(loop.size());
      msg.str("");
      msg << "filled " << c.holes_filled << (c.holes_filled == 1 ? " hole" : " holes") << " (" << c.hole_edges_filled
          << " border edges; a skirt from the largest would cut the surface: " << problem << ")";
    } else {
      return refuse("a skirt straight down from its rim (" + std::to_string(loop.size()) + " edges) " +
                        (rr.ok ? "fails: " + problem : "is impossible: " + problem),
                    "turn the model so the open side faces down (--up), or close it in a modeller");
    }
  }
  // Filled holes may cross the surface where a scan gap was ragged: the mold's repair
  // (autorefinement) resolves that, so only the orientation is settled here.
  if (c.kind == SurfaceKind::kHoles && signed_volume(c.mesh) < 0) flip_faces(c.mesh);
  c.message = msg.str();
  return c;
}

}  // namespace tf::sim
