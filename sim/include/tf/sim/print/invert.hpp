#pragma once
// Projection and inversion (paper §3.4, steps 2): the print image is the model's texture
// carried from the model surface to the flat sheet through the simulated deformation.
//
// Per print pixel: its centre is a point on the flat sheet; the flat sheet triangle under it
// and the barycentric coordinates there give the same point on the formed sheet; a ray from
// there along the formed sheet's normal (Embree) finds the model surface the sheet lies on,
// and the model triangle hit with its barycentric coordinates gives per-corner UVs and a
// bilinear texture lookup. Every pixel is computed exactly this way, so the print keeps the
// texture's detail at any print resolution and whatever the size of the model's triangles,
// and UV seams neither crack nor bleed (each pixel uses the UVs of the one triangle it hits).
// docs/print-image.md says why rays start on the sheet and how the model faces the sheet
// never reaches are found (rays from the model along its outward normal).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"
#include "tf/sim/progress.hpp"

namespace tf::sim {

struct FormingResult;
struct Params;

// The sheet as the inversion needs it: the same triangles flat (mm, origin at the sheet
// centre, x right, y away from the operator) and formed (metres, in the model's coordinates).
struct SheetCorrespondence {
  Faces F;
  Eigen::Matrix<double, Eigen::Dynamic, 2> flat_mm;
  Vertices formed_m;
};
SheetCorrespondence correspondence_of(const FormingResult& r);
// From a FORMED.obj as `thermoform simulate` writes it (docs/simulation.md) and load_model reads
// it: positions are the formed sheet, the texture coordinates the flat position in mm
// (u = x_mm, v = y_mm). Corners that share a position but not a flat position become separate
// vertices. Throws tf::sim::Error naming the file when it has no UVs on every face.
SheetCorrespondence correspondence_from_formed_mesh(const Mesh& formed_obj);

// Pixel grid of a print covering the whole sheet at `dpi`, centred on the sheet centre, row 0
// at the sheet's +y edge, column 0 at its -x edge (unmirrored: the sheet seen from above).
struct PrintGeometry {
  double sheet_width_mm = 0;   // along x
  double sheet_length_mm = 0;  // along y
  double dpi = 300;
  int width_px = 0;
  int height_px = 0;

  static PrintGeometry for_sheet(double sheet_width_mm, double sheet_length_mm, double dpi);
  double pixel_mm() const { return 25.4 / dpi; }
  // Flat-sheet position (mm) of a pixel's centre, and the (fractional) pixel at a position.
  Eigen::Vector2d pixel_centre_mm(int col, int row) const;
  Eigen::Vector2d pixel_of_mm(const Eigen::Vector2d& xy_mm) const;  // (col, row), pixel centres at .5
};

struct InversionOptions {
  double dpi = 300;
  // A sheet point lies on the model when the model surface is this close along the sheet's
  // normal (either side). Larger than the sheet thickness; smaller than the gaps at which a
  // bridging sheet no longer carries the texture where the model has it.
  double max_gap_mm = 2.0;
  Eigen::Vector3d background_rgb{1, 1, 1};
  // Clear windows (paper figure 12): model surface that must stay unprinted, so that a
  // transparent sheet stays clear there (laser toner has no white: unprinted is clear). Faces
  // of the materials named here, and texels whose alpha is below clear_alpha_below.
  std::vector<std::string> clear_materials;
  double clear_alpha_below = 0.5;
  // Per model texture (Mesh::textures) its alpha channel or empty: load_texture_alpha(model).
  std::vector<std::vector<std::uint8_t>> texture_alpha;
};

struct InversionReport {
  int model_faces = 0;
  int reached_faces = 0;               // the sheet lies on them (ray from the face's centre)
  int unreached_faces = 0;             // undercuts, underside, areas the sheet bridges
  double model_area_mm2 = 0;
  double unreached_area_mm2 = 0;
  double covered_print_area_mm2 = 0;   // print area that shows the model (clear windows included)
  double clear_print_area_mm2 = 0;     // of it, clear windows: left unprinted
  double clear_model_area_mm2 = 0;     // model faces of a clear material the sheet reaches
  long long rays = 0;
  bool textured = false;               // false: material colours were printed
  std::vector<std::string> warnings;
  std::vector<char> face_reached;      // per model face, 1 reached
  double wall_time_s = 0;
};

struct PrintImage {
  PrintGeometry geometry;
  Image image;                        // unmirrored, the sheet seen from above
  std::vector<std::uint8_t> covered;  // per pixel, 1 where it shows the model
  std::vector<std::uint8_t> clear;    // per pixel, 1 where the model is a clear window: the
                                      // pixel is covered but unprinted (white, no toner)
  InversionReport report;
};

// Throws tf::sim::Error (naming model.source_path) for an empty or inconsistent sheet, a
// model without faces, a clear material the model does not have (the message lists its materials), a sheet that reaches none of the model's surface, or a print too
// large to allocate. Untextured models print their material colours (with a warning);
// textures that are missing on a textured material are an error.
PrintImage invert_to_print(const SheetCorrespondence& sheet, const Mesh& model, double sheet_width_mm,
                           double sheet_length_mm, const InversionOptions& options,
                           const ProgressFn& progress = {});

// The colour the model shows at face f, barycentric (b1, b2) (point = (1-b1-b2) v0 + b1 v1 + b2 v2):
// texture through per-corner UVs, or the material colour. In [0,1]^3.
Eigen::Vector3d model_colour_at(const Mesh& model, int face, double b1, double b2);

// Forward map for checks and pictures: where on the flat sheet (mm) the point `p_m` of the
// model, with outward normal `n`, lies, if the formed sheet is within max_gap_mm of it along
// n. One Embree scene of the formed sheet, reused for many queries.
class SheetLocator {
 public:
  SheetLocator(const SheetCorrespondence& sheet, double max_gap_mm);
  ~SheetLocator();
  SheetLocator(const SheetLocator&) = delete;
  SheetLocator& operator=(const SheetLocator&) = delete;
  bool flat_point(const Eigen::Vector3d& p_m, const Eigen::Vector3d& n, Eigen::Vector2d& flat_mm) const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace tf::sim
