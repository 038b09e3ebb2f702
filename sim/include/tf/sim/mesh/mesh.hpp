#pragma once
// The triangle mesh shared by sim/ and vision/: positions in metres (SI inside the code;
// files are in millimetres and converted at the edge, see mesh_io.hpp), faces, per-corner
// texture coordinates (so UV seams survive), and per-face materials with their textures.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace tf::sim {

using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3>;  // one row per vertex, metres
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3>;        // one row per triangle, CCW seen from outside
using TexCoords = Eigen::Matrix<double, Eigen::Dynamic, 2>;  // one row per UV, [0,1]^2, v up (OBJ convention)

// An 8-bit RGB image, row 0 at the top. Kept free of OpenCV so this header stays light.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3, row-major
  std::string source_path;        // where it was loaded from ("" if generated)

  bool empty() const { return width <= 0 || height <= 0; }
  // Bilinear sample at UV (u right, v up, both in [0,1], wrapped), colour in [0,1]^3.
  Eigen::Vector3d sample_bilinear(double u, double v) const;
};

struct Material {
  std::string name;
  Eigen::Vector3d diffuse_rgb{0.8, 0.8, 0.8};  // linear-ish display colour in [0,1]
  int texture = -1;                            // index into Mesh::textures, -1 when untextured
  std::string texture_path;                    // as named by the model file (kept for messages)
  std::string texture_file;   // texture_path resolved against the model's folder ("" if none)
  std::string texture_error;  // why the texture could not be loaded ("" when loaded or none)
};

struct Mesh {
  Vertices V;
  Faces F;
  TexCoords UV;           // may be empty
  Faces FUV;              // per face, indices into UV; rows of -1 where a face has no UVs; empty if UV is
  Eigen::VectorXi face_material;  // per face, index into materials; empty if no materials
  std::vector<Material> materials;
  std::vector<Image> textures;
  std::string source_path;  // the file it came from, for messages

  int num_vertices() const { return static_cast<int>(V.rows()); }
  int num_faces() const { return static_cast<int>(F.rows()); }
  bool has_uvs() const { return UV.rows() > 0 && FUV.rows() == F.rows(); }
};

// Axis-aligned bounds of the vertices (metres). Empty mesh: min = +inf, max = -inf.
struct Bounds {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
  Eigen::Vector3d size() const { return max - min; }
};
Bounds bounds(const Vertices& V);

// Area-weighted unit vertex normals (the sum of the incident faces' (b - a) x (c - a),
// normalised; zero for a vertex without area). For the sheet, whose faces are CCW seen from
// +z when flat, they point away from the mold.
Vertices vertex_normals(const Vertices& V, const Faces& F);

}  // namespace tf::sim
