#pragma once
// Closing an open model into a solid before it is molded or simulated.
//
// What kind of surface a model is decides how it is closed:
// - closed: nothing to do;
// - a surface with one rim (a relief, a terrain, a face, the front of a scan): one boundary
//   loop that encloses most of the model seen from above. It is closed by a skirt straight
//   down from the rim to the base plane and a flat bottom (the rim projected onto that
//   plane), so the solid is the material under the surface. Hole filling would instead span
//   a cap across the rim, through or over the model (issue 10's relief);
// - small holes (scan gaps): filled (CGAL triangulate_hole), also on a rimmed surface;
// - anything else (two rims, a hole too large to fill, a rim whose skirt would cut through
//   the surface because the surface hangs below it) is refused with the reason.
// The model must be placed (z up, platform at z = 0). CGAL stays in the .cpp.
#include <string>
#include <string_view>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

enum class SurfaceKind {
  kClosed,       // no boundary edges
  kHoles,        // closed by filling its holes
  kRim,          // one rim (relief, terrain, face, front scan): skirt + flat bottom (+ holes filled)
  kNonManifold,  // open but not an oriented manifold: left to the mold's soup repair
  kRefused,      // cannot be closed; `message` says why and what to do
};
std::string_view surface_kind_name(SurfaceKind k);  // "closed", "holes", "rim", "non_manifold", "refused"

struct CloseSurfaceOptions {
  int max_hole_edges = 200;      // holes with more border edges are not filled
  // A boundary loop is a rim when its outline seen from above encloses at least this share of
  // the model's own top-view area (a relief's rim encloses all of it, a scan gap very little).
  double rim_area_fraction = 0.5;
  // When the surface touches the base plane inside its rim (a relief with a background at
  // height 0), the bottom goes this much lower so the solid has thickness everywhere.
  double plinth_mm = 2.0;
};

struct SurfaceClosing {
  SurfaceKind kind = SurfaceKind::kClosed;
  Mesh mesh;                  // the closed model: the input's faces first, in order, then new ones
  int input_faces = 0;        // faces [0, input_faces) are the input's (UVs and materials kept)
  int boundary_loops = 0;     // before closing
  int border_edges = 0;
  int holes_filled = 0;
  int hole_edges_filled = 0;
  int rim_edges = 0;          // kRim: edges of the rim loop
  double lifted_m = 0;        // kRim with a plinth: how far the result was raised to stand on z = 0
  std::string message;        // what was done ("closed by a skirt ...") or why it was refused
};

// Never throws for a surface it cannot close (kind = kRefused); throws tf::sim::Error only for
// input that is not a mesh (empty, indices out of range).
SurfaceClosing close_open_surface(const Mesh& placed, const CloseSurfaceOptions& options = {});

}  // namespace tf::sim
