#pragma once
// Model checks before anything is simulated or printed: one Defect per defect class found,
// with how many items have it and one example, in a sentence that names the model file and
// says what to do. Errors make the model unusable (the CLI exits non-zero); warnings make the
// result worse (a missing texture gives a plain print image); infos are facts worth knowing.
#include <string>
#include <string_view>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

enum class Severity { kInfo, kWarning, kError };
std::string_view severity_name(Severity s);  // "info", "warning", "error"

enum class DefectKind {
  kEmptyMesh,            // error: no vertices or no faces
  kNonFiniteCoordinate,  // error: NaN / Inf in positions (or UVs)
  kMissingVertex,        // error: face indices outside the vertex array
  kMissingTexCoord,      // error: face UV indices outside the UV array
  kMissingMaterial,      // error: face material indices outside the material list
  kUnreadableTexture,    // warning: a material's texture file is missing or cannot be decoded
  kFacesWithoutUVs,      // warning (info for a model with no textures and no UVs at all)
  kDegenerateFace,       // warning: repeated corner or (near) zero area
  kNonManifoldEdge,      // warning: an edge shared by more than two faces
  kInconsistentWinding,  // warning: two faces traverse a shared edge in the same direction
  kBoundaryEdge,         // info: an edge of one face only (the mesh is open)
  kUnitsSuspect,         // warning: under ~1 mm or over ~5 m across
};
std::string_view defect_kind_name(DefectKind k);  // snake_case, for JSON reports

struct Defect {
  DefectKind kind;
  Severity severity;
  long count;            // how many items (faces, edges, vertices, materials) have it
  std::string message;   // "duck.obj: 3 faces have (near) zero area, e.g. face 17 ...; ..."
};

struct ValidateOptions {
  double min_extent_m = 1e-3;         // smaller than this across: probably exported in metres
  double max_extent_m = 5.0;          // larger: probably exported in micrometres or tenths
  double degenerate_area_rel = 1e-12; // face area below this times (bounding-box diagonal)^2
};

std::vector<Defect> validate_mesh(const Mesh& mesh, const ValidateOptions& options = {});
bool has_errors(const std::vector<Defect>& defects);

}  // namespace tf::sim
