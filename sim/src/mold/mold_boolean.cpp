// The one translation unit of tf_sim that includes CGAL: solid repair (PMP repair,
// stitching, hole filling, autorefinement) and corefinement booleans for the molds.
//
// Kernel: Exact_predicates_inexact_constructions. Corefinement decides every orientation and
// coplanarity exactly (the box's floor and the model's base are coplanar by construction, so
// that matters) while the new intersection points are rounded to doubles; the exact-
// constructions kernel is several times slower and its points are rounded on output anyway.
#include "tf/sim/mold/mold_boolean.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <sstream>

#include "tf/sim/error.hpp"

namespace tf::sim {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SM = CGAL::Surface_mesh<Point>;
using Polygon = std::vector<std::size_t>;

struct Soup {
  std::vector<Point> points;
  std::vector<Polygon> polygons;
};

Soup to_soup(const Mesh& mesh, const std::string& what) {
  Soup s;
  s.points.reserve(mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Eigen::Vector3d p = mesh.V.row(i);
    if (!p.allFinite()) {
      std::ostringstream m;
      m << what << ": vertex " << i << " has a non-finite coordinate; fix or re-export the model";
      throw Error(m.str());
    }
    s.points.emplace_back(p.x(), p.y(), p.z());
  }
  s.polygons.reserve(mesh.F.rows());
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    Polygon poly(3);
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k);
      if (v < 0 || v >= mesh.V.rows()) {
        std::ostringstream m;
        m << what << ": face " << f << " references missing vertex " << v << " (the model has "
          << mesh.V.rows() << " vertices); re-export the model";
        throw Error(m.str());
      }
      poly[k] = static_cast<std::size_t>(v);
    }
    s.polygons.push_back(std::move(poly));
  }
  return s;
}

// Straight conversion for meshes that already share vertices and are manifold (our own
// boxes and prepared solids): keeps the vertex order, so coplanar inputs stay coplanar.
SM to_surface_mesh(const Mesh& mesh, const std::string& what) {
  Soup s = to_soup(mesh, what);
  if (!PMP::is_polygon_soup_a_polygon_mesh(s.polygons)) {
    // Pinched vertices (two parts touching at a point): give each fan its own copy.
    PMP::orient_polygon_soup(s.points, s.polygons);
  }
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(s.points, s.polygons, sm);
  return sm;
}

Mesh from_surface_mesh(SM& sm) {
  if (sm.has_garbage()) sm.collect_garbage();
  Mesh out;
  out.V.resize(static_cast<Eigen::Index>(sm.number_of_vertices()), 3);
  for (SM::Vertex_index v : sm.vertices()) {
    const Point& p = sm.point(v);
    out.V.row(static_cast<Eigen::Index>(v.idx())) << p.x(), p.y(), p.z();
  }
  out.F.resize(static_cast<Eigen::Index>(sm.number_of_faces()), 3);
  Eigen::Index row = 0;
  for (SM::Face_index f : sm.faces()) {
    int k = 0;
    for (SM::Vertex_index v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) out.F(row, k) = static_cast<int>(v.idx());
      ++k;
    }
    if (k != 3) throw Error("mold boolean produced a non-triangle face (a bug; please report it)");
    ++row;
  }
  return out;
}

int count_border_edges(const SM& sm) {
  int n = 0;
  for (SM::Edge_index e : sm.edges()) {
    if (sm.is_border(e)) ++n;
  }
  return n;
}

int count_degenerate_faces(const SM& sm) {
  int n = 0;
  for (SM::Face_index f : sm.faces()) {
    if (PMP::is_degenerate_triangle_face(f, sm)) ++n;
  }
  return n;
}

std::vector<SM::Halfedge_index> boundary_cycles(SM& sm) {
  std::vector<SM::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(sm, std::back_inserter(cycles));
  return cycles;
}

int cycle_length(const SM& sm, SM::Halfedge_index h) {
  int n = 0;
  for (auto hh : CGAL::halfedges_around_face(h, sm)) {
    (void)hh;
    ++n;
  }
  return n;
}

// Corefinement progress: CGAL's visitor hooks mapped onto one stage's fraction.
struct ProgressState {
  ProgressFn fn;
  std::string stage;
  std::size_t faces_total = 0;
  std::size_t faces_done = 0;
  int last_percent = -1;
  void at(double fraction, const char* detail) {
    const int percent = static_cast<int>(fraction * 100.0);
    if (percent == last_percent) return;
    last_percent = percent;
    report(fn, stage, fraction, detail);
  }
};

struct ProgressVisitor : PMP::Corefinement::Default_visitor<SM> {
  std::shared_ptr<ProgressState> state;
  explicit ProgressVisitor(std::shared_ptr<ProgressState> s) : state(std::move(s)) {}
  void start_filtering_intersections() const { state->at(0.0, "finding intersecting faces"); }
  void progress_filtering_intersections(double d) const { state->at(0.4 * d, "finding intersecting faces"); }
  void start_triangulating_faces(std::size_t n) const {
    state->faces_total = n;
    state->faces_done = 0;
    state->at(0.4, "splitting faces along the intersection");
  }
  void triangulating_faces_step() const {
    ++state->faces_done;
    if (state->faces_total > 0) {
      state->at(0.4 + 0.4 * static_cast<double>(state->faces_done) / static_cast<double>(state->faces_total),
                "splitting faces along the intersection");
    }
  }
  void start_building_output() const { state->at(0.85, "building the result"); }
  void end_building_output() const { state->at(1.0, "done"); }
};

enum class BoolOp { difference, union_ };

Mesh run_boolean(const Mesh& a, const Mesh& b, BoolOp op, const ProgressFn& progress, const std::string& stage) {
  SM sa = to_surface_mesh(a, stage + " (first operand)");
  SM sb = to_surface_mesh(b, stage + " (second operand)");
  SM out;
  auto state = std::make_shared<ProgressState>();
  state->fn = progress;
  state->stage = stage;
  ProgressVisitor visitor(state);
  bool ok = false;
  try {
    if (op == BoolOp::difference) {
      ok = PMP::corefine_and_compute_difference(sa, sb, out, PMP::parameters::visitor(visitor));
    } else {
      ok = PMP::corefine_and_compute_union(sa, sb, out, PMP::parameters::visitor(visitor));
    }
  } catch (const std::exception& e) {
    throw Error(stage + ": CGAL corefinement failed (" + e.what() +
                "); check the model with `thermoform mold` repair messages");
  }
  if (!ok) {
    throw Error(stage + ": CGAL corefinement could not build a valid solid (the result would be non-manifold, "
                "e.g. the model touches the mold box along an edge only); change the wall/base thickness or the model");
  }
  report(progress, stage, 1.0, "done");
  return from_surface_mesh(out);
}

// How far the copies of a pinch vertex are moved into their own part: far below print
// resolution (and 1000 times above the float precision of a model file in millimetres at
// 10 cm) yet far above the round-off of the booleans that follow, which must see the parts
// apart.
constexpr double kPinchSeparation = 1e-6;

// Where parts of a surface touch at one point (two spheres pole to pole, or what
// autorefinement leaves where a surface crossed itself, as on the Collada duck) the vertex is
// non-manifold, or, once split by orient_polygon_soup or duplicate_non_manifold_vertices, two
// vertices at the same position, which CGAL counts as a self-intersection and corefinement
// refuses as input. This splits every non-manifold vertex and moves each vertex of a group at
// one position by kPinchSeparation along its own fan's area-weighted normal, to the side away
// from the other fans' rings and towards its own ring (decided geometrically, so the faces'
// orientation, which may not be fixed yet, does not matter): the parts then no longer touch. The move is capped at 1/4 of
// the fan's shortest edge so that it cannot fold a tiny triangle. Returns the number of
// positions where parts touched.
std::size_t separate_pinched_vertices(SM& sm) {
  PMP::duplicate_non_manifold_vertices(sm);
  std::map<std::array<double, 3>, std::vector<SM::Vertex_index>> at;
  for (SM::Vertex_index v : sm.vertices()) {
    const Point& p = sm.point(v);
    at[{p.x(), p.y(), p.z()}].push_back(v);
  }
  std::size_t separated = 0;
  for (const auto& [position, group] : at) {
    if (group.size() < 2) continue;
    ++separated;
    const Point p = sm.point(group.front());
    std::vector<K::Vector_3> normal;  // unit normal of each fan
    std::vector<double> step;
    std::vector<std::vector<Point>> ring;
    for (SM::Vertex_index v : group) {
      K::Vector_3 n(0, 0, 0);
      double shortest = std::numeric_limits<double>::infinity();
      ring.emplace_back();
      for (SM::Halfedge_index h : CGAL::halfedges_around_target(sm.halfedge(v), sm)) {
        const Point& a = sm.point(sm.source(h));
        ring.back().push_back(a);
        shortest = std::min(shortest, std::sqrt(CGAL::squared_distance(a, p)));
        if (sm.is_border(h)) continue;
        const Point& c = sm.point(sm.target(sm.next(h)));
        n = n + CGAL::cross_product(p - a, c - a);  // twice the area times the unit normal
      }
      const double len = std::sqrt(n.squared_length());
      normal.push_back(len > 0 ? n / len : K::Vector_3(0, 0, 0));
      step.push_back(std::min(kPinchSeparation, 0.25 * shortest));
    }
    for (std::size_t i = 0; i < group.size(); ++i) {
      // > 0: the other fans lie more on this fan's +normal side than its own ring does (a flat
      // fan's own ring lies in its plane, a cone tip's ring towards its own part); move away.
      double side = 0;
      for (std::size_t j = 0; j < group.size(); ++j) {
        const double w = j == i ? -1.0 : 1.0 / static_cast<double>(group.size() - 1);
        for (const Point& q : ring[j]) side += w * (normal[i] * (q - p)) / static_cast<double>(ring[j].size());
      }
      // A tie (every fan flat in one plane): into the material of an outward-oriented solid.
      const double sign = side >= 0 ? -1.0 : 1.0;
      sm.point(group[i]) = p + normal[i] * (sign * step[i]);
    }
  }
  return separated;
}

std::string pinch_repair_message(std::size_t n) {
  return "separated the parts by " + std::to_string(static_cast<int>(std::lround(kPinchSeparation * 1e9))) +
         " nm at " + std::to_string(n) + (n == 1 ? " point" : " points") + " where they touched";
}

}  // namespace

std::string SolidDefects::summary() const {
  std::ostringstream s;
  const char* sep = "";
  if (holes > 0) {
    s << sep << holes << (holes == 1 ? " hole" : " holes") << " (" << border_edges << " border edges)";
    sep = ", ";
  } else if (border_edges > 0) {
    s << sep << border_edges << " border edges";
    sep = ", ";
  }
  if (degenerate_faces > 0) {
    s << sep << degenerate_faces << " zero-area faces";
    sep = ", ";
  }
  if (duplicate_or_degenerate > 0) {
    s << sep << duplicate_or_degenerate << " duplicate or degenerate polygons/points";
    sep = ", ";
  }
  if (non_manifold_vertices > 0) {
    s << sep << "non-manifold vertices or edges";
    sep = ", ";
  }
  if (self_intersecting) {
    s << sep << "self-intersecting";
    sep = ", ";
  }
  if (closed && !self_intersecting && !bounds_volume) {
    s << sep << "inconsistently oriented or nested shells";
    sep = ", ";
  }
  if (*sep == '\0') s << "no defects";
  return s.str();
}

SolidDefects diagnose_solid(const Mesh& mesh) {
  SolidDefects d;
  Soup s = to_soup(mesh, mesh.source_path.empty() ? "model" : mesh.source_path);
  const std::size_t np = s.points.size();
  const std::size_t nf = s.polygons.size();
  PMP::repair_polygon_soup(s.points, s.polygons);
  // Unreferenced points are dropped too; only count polygons and merged points as defects.
  d.duplicate_or_degenerate = static_cast<int>(nf - s.polygons.size());
  (void)np;
  if (!PMP::orient_polygon_soup(s.points, s.polygons)) d.non_manifold_vertices = 1;
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(s.points, s.polygons, sm);
  d.degenerate_faces = count_degenerate_faces(sm);
  d.border_edges = count_border_edges(sm);
  d.holes = static_cast<int>(boundary_cycles(sm).size());
  d.closed = CGAL::is_closed(sm);
  d.self_intersecting = PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm);
  d.bounds_volume = d.closed && !d.self_intersecting && PMP::does_bound_a_volume(sm);
  return d;
}

Mesh prepare_solid(const Mesh& mesh, const std::string& what, const SolidRepairOptions& options,
                   std::vector<std::string>& repairs) {
  if (mesh.F.rows() == 0 || mesh.V.rows() == 0) {
    throw Error(what + ": the model has no faces; export it with its triangles");
  }
  const auto refuse = [&](const std::string& defect, const std::string& todo) {
    throw Error(what + ": " + defect + "; " + todo);
  };
  const std::string repair_hint = options.repair ? "" : " (repair is off; allow repair or fix the model)";

  Soup s = to_soup(mesh, what);
  const std::size_t nf = s.polygons.size();
  PMP::repair_polygon_soup(s.points, s.polygons);
  if (s.polygons.size() != nf) {
    const std::size_t removed = nf - s.polygons.size();
    if (!options.repair) refuse(std::to_string(removed) + " duplicate or degenerate faces", "fix the model" + repair_hint);
    repairs.push_back("removed " + std::to_string(removed) + " duplicate or degenerate faces");
  }
  if (s.polygons.empty()) refuse("every face is degenerate", "export the model with real triangles");
  if (!PMP::orient_polygon_soup(s.points, s.polygons)) {
    if (!options.repair) refuse("non-manifold vertices or edges", "fix the model" + repair_hint);
    repairs.push_back("split non-manifold vertices/edges so that every face could be oriented consistently");
  }
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(s.points, s.polygons, sm);

  if (const int degenerate = count_degenerate_faces(sm); degenerate > 0) {
    if (!options.repair) refuse(std::to_string(degenerate) + " zero-area faces", "fix the model" + repair_hint);
    PMP::remove_degenerate_faces(sm);
    sm.collect_garbage();
    repairs.push_back("removed " + std::to_string(degenerate) + " zero-area faces");
  }

  if (const int border = count_border_edges(sm); border > 0) {
    if (!options.repair) {
      refuse("the surface is not closed (" + std::to_string(border) + " border edges)",
             "close the holes in a modeller" + repair_hint);
    }
    const std::size_t stitched = PMP::stitch_borders(sm);
    if (stitched > 0) repairs.push_back("stitched " + std::to_string(stitched) + " pairs of coincident border edges");
    const auto cycles = boundary_cycles(sm);
    int filled = 0;
    int filled_edges = 0;
    for (SM::Halfedge_index h : cycles) {
      const int len = cycle_length(sm, h);
      if (len > options.max_hole_edges) {
        refuse("a hole with " + std::to_string(len) + " border edges (more than " +
                   std::to_string(options.max_hole_edges) + " are not filled automatically)",
               "close it in a modeller, or add a base so the model is a closed solid");
      }
      std::vector<SM::Face_index> new_faces;
      PMP::triangulate_hole(sm, h, std::back_inserter(new_faces));
      if (new_faces.empty()) refuse("a hole with " + std::to_string(len) + " edges that CGAL could not fill", "close it in a modeller");
      ++filled;
      filled_edges += len;
    }
    if (filled > 0) {
      repairs.push_back("filled " + std::to_string(filled) + (filled == 1 ? " hole" : " holes") + " (" +
                        std::to_string(filled_edges) + " border edges)");
    }
    if (!CGAL::is_closed(sm)) refuse("the surface is still open after repair", "close the holes in a modeller");
  }

  std::size_t pinches = 0;
  const auto separate_pinches = [&]() -> bool {
    const std::size_t n = separate_pinched_vertices(sm);
    if (n > 0 && !options.repair) refuse("parts of the surface touch at a single point", "separate or join them" + repair_hint);
    pinches += n;
    return n > 0;
  };
  separate_pinches();
  if (PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm)) {
    if (!options.repair) refuse("the surface intersects itself", "remove the intersections in a modeller" + repair_hint);
    bool fixed = false;
    try {
      fixed = PMP::experimental::autorefine_and_remove_self_intersections(sm);
    } catch (const std::exception&) {
      fixed = false;
    }
    if (fixed) {
      sm.collect_garbage();
      separate_pinches();
      fixed = CGAL::is_closed(sm) && !PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm);
    }
    if (!fixed) {
      refuse("the surface intersects itself and CGAL's autorefinement could not resolve it",
             "make the model one closed, non-intersecting surface (boolean union of its parts) in a modeller");
    }
    repairs.push_back("resolved self-intersections (CGAL autorefine and remove self-intersections)");
  }

  if (!PMP::does_bound_a_volume(sm)) {
    if (!options.repair) refuse("the faces are not oriented to bound a volume", "fix the normals" + repair_hint);
    PMP::orient_to_bound_a_volume(sm);
    if (!PMP::does_bound_a_volume(sm)) refuse("the surface does not bound a volume", "fix the model in a modeller");
    repairs.push_back("reoriented faces so that the surface bounds a volume");
  }
  // Autorefinement can leave parts touching at a single vertex (it does on the Collada duck,
  // where the surface crossed itself), and a reorientation can expose one. Separated pinches
  // are checked again: what leaves here goes into corefinement, which requires a valid solid,
  // so a repair step that did not do what it should is reported, not passed on.
  const bool moved = separate_pinches();
  if (pinches > 0) repairs.push_back(pinch_repair_message(pinches));
  if (moved && (!CGAL::is_closed(sm) || PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm) ||
                !PMP::does_bound_a_volume(sm))) {
    refuse("the repaired surface is still not a closed, non-intersecting solid",
           "make the model one closed, non-intersecting surface (boolean union of its parts) in a modeller");
  }
  Mesh out = from_surface_mesh(sm);
  out.source_path = mesh.source_path;
  return out;
}

Mesh solid_difference(const Mesh& a, const Mesh& b, const ProgressFn& progress, const std::string& stage) {
  return run_boolean(a, b, BoolOp::difference, progress, stage);
}

Mesh solid_union(const Mesh& a, const Mesh& b, const ProgressFn& progress, const std::string& stage) {
  return run_boolean(a, b, BoolOp::union_, progress, stage);
}

std::vector<std::string> solid_problems(const Mesh& mesh) {
  std::vector<std::string> p;
  Soup s = to_soup(mesh, "mold");
  // Points no face uses would be isolated vertices, which CGAL's volume test does not accept.
  PMP::remove_isolated_points_in_polygon_soup(s.points, s.polygons);
  if (!PMP::is_polygon_soup_a_polygon_mesh(s.polygons)) {
    p.push_back("its faces do not form one oriented manifold surface (an edge shared by more than two faces, "
                "or faces wound against their neighbours)");
    return p;
  }
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(s.points, s.polygons, sm);
  if (const int b = count_border_edges(sm); b > 0) {
    p.push_back("open: " + std::to_string(b) + " border edges in " + std::to_string(boundary_cycles(sm).size()) +
                " holes");
  }
  if (PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm)) p.push_back("self-intersecting");
  if (p.empty() && !PMP::does_bound_a_volume(sm)) p.push_back("its faces do not bound a volume (inside out or nested shells)");
  return p;
}

bool is_closed_solid(const Mesh& mesh) {
  Soup s = to_soup(mesh, "mesh");
  if (!PMP::is_polygon_soup_a_polygon_mesh(s.polygons)) return false;
  SM sm;
  PMP::polygon_soup_to_polygon_mesh(s.points, s.polygons, sm);
  return CGAL::is_closed(sm) && !PMP::does_self_intersect<CGAL::Parallel_if_available_tag>(sm) &&
         PMP::does_bound_a_volume(sm);
}

}  // namespace tf::sim
