#pragma once
// A small software rasteriser for the pictures the pipeline writes (preview.png, thickness.png,
// the undercut picture): z-buffered triangles seen by an orthographic or a perspective camera,
// coloured per vertex, per face or by a texture looked up through per-corner UVs (so UV seams
// stay sharp), optionally Lambert-shaded by one directional light. Rows are split over TBB
// tasks. Pictures only: no anti-aliasing beyond `supersample`, no clipping against the near
// plane (triangles with a corner behind the camera are skipped; frame_bounds keeps the eye
// outside the object).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Bilinear texture lookup at UV (u right, v up, wrapped: textures repeat), colour in [0,1]^3,
// texel centres at (i + 0.5) / width. The one sampler the renderer and the print image use.
Eigen::Vector3d sample_texture(const Image& image, double u, double v);
// The same bilinear lookup of an alpha channel that goes with `image` (width * height, 255
// opaque), in [0,1]; 1 when `alpha` is empty or does not match the image.
double sample_texture_alpha(const Image& image, const std::vector<std::uint8_t>& alpha, double u, double v);

struct Camera {
  bool perspective = true;
  Eigen::Vector3d eye{0, 0, 1};
  Eigen::Vector3d target{0, 0, 0};
  Eigen::Vector3d up{0, 1, 0};
  double fov_y_deg = 35.0;     // perspective: vertical field of view
  double ortho_height = 1.0;   // orthographic: world units visible from the bottom to the top row
};

// A camera that looks at the box `b` along `view_dir` (from the eye towards the box), the
// box filling about 90 % of a picture of the given aspect (width / height).
Camera frame_bounds(const Bounds& b, const Eigen::Vector3d& view_dir, const Eigen::Vector3d& up,
                    bool perspective, double aspect, double fov_y_deg = 35.0);

// What to draw. A texture with an alpha channel (texture_alpha) cuts the surface away where its
// alpha is below one half (alpha test: what lies behind shows through). Exactly one colour source is used per face, in this order: the face's texture
// (face_texture >= 0 and the face has UVs), vertex_rgb, face_rgb, base_rgb.
struct RenderMesh {
  Vertices V;                                      // positions, any unit (the camera's)
  Faces F;
  Eigen::Matrix<double, Eigen::Dynamic, 3> vertex_rgb;  // empty or one row per vertex, [0,1]
  Eigen::Matrix<double, Eigen::Dynamic, 3> face_rgb;    // empty or one row per face, [0,1]
  TexCoords UV;                                    // per-corner UVs through FUV (may be empty)
  Faces FUV;                                       // empty or one row per face; -1 rows: no UVs
  Eigen::VectorXi face_texture;                    // empty or per face: index into textures, -1 none
  std::vector<const Image*> textures;              // not owned; must outlive render()
  std::vector<const std::vector<std::uint8_t>*> texture_alpha;  // empty, or per texture: null or
                                                   // its alpha channel (not owned)
  Eigen::Vector3d base_rgb{0.8, 0.8, 0.8};
};

// A model as the renderer draws it: its textures where it has them, material colours elsewhere.
// The returned RenderMesh points at `m`'s textures: keep `m` alive while rendering.
RenderMesh render_mesh_from(const Mesh& m);

struct RenderOptions {
  int width = 800;
  int height = 600;
  Camera camera;
  Eigen::Vector3d background_rgb{1, 1, 1};
  bool shade = true;                               // Lambert: ambient + (1-ambient) |n.l|
  Eigen::Vector3d light_dir{0.3, -0.4, 1.0};       // towards the light, world frame
  double ambient = 0.3;
  bool cull_back_faces = false;                    // false: both sides drawn (open sheets)
  bool smooth_normals = true;                      // shade with area-weighted vertex normals
  int supersample = 1;                             // n x n samples per pixel, box-filtered
  int checker_px = 0;                              // > 0: the background is a light grey checkerboard
                                                   // of squares this many pixels wide (see-through regions)
};

// Per-pixel depth and face ids come with the picture for callers that need them.
struct RenderResult {
  Image image;
  std::vector<float> depth;   // width*height, distance along the view axis at the pixel's first
                              // sample; +inf where nothing was drawn
  std::vector<int> face;      // width*height, the face drawn at that sample, -1 where none
};

// Throws tf::sim::Error for sizes <= 0, a degenerate camera, or inconsistent attribute sizes.
RenderResult render(const RenderMesh& mesh, const RenderOptions& options);

}  // namespace tf::sim
