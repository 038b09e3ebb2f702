#pragma once
// Model files in and out. Files are in millimetres; tf::sim::Mesh is in metres: the
// conversion happens here and nowhere else.
//
// load_model reads anything assimp reads (OBJ+MTL, glTF 2 / GLB, Collada, PLY, STL, 3DS, FBX,
// ...): triangulated, the scene graph pre-transformed into one mesh, positions welded so that
// faces share vertices (UVs stay per corner in Mesh::UV / Mesh::FUV, so seams survive),
// materials with their diffuse colour and diffuse texture. Texture paths are resolved relative
// to the model file; textures that are missing or unreadable are NOT an error here (the
// material keeps texture_path, Material::texture stays -1): validate_mesh reports them.
#include <string>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// What a file's coordinates mean, by format. OBJ, STL, PLY and the rest carry no unit: the
// project reads them as millimetres, z up. Collada declares its unit (<unit meter=...>) and
// assimp applies it, giving metres; glTF is metres by its specification. assimp turns both
// to y up (Collada's <up_axis> is honoured), so their models stand on the x-z plane.
struct FormatConvention {
  double file_unit_m;  // length of one coordinate unit as assimp hands it to us, metres
  char up_axis;        // 'y' or 'z': the axis that points up in the model as loaded
};
FormatConvention format_convention(const std::string& path);

struct LoadOptions {
  double file_unit_m = 0.0;    // one file unit in metres; 0 = by format (format_convention)
  bool load_textures = true;   // false: keep texture paths, skip decoding the images
  bool weld = true;            // merge vertices at identical positions (exact match after transform)
};

// Throws tf::sim::Error naming the file and what to do when it is missing, unreadable or in a
// format assimp does not know.
Mesh load_model(const std::string& path, const LoadOptions& options = {});

// Binary STL in millimetres (positions times 1/file_unit_m). Throws tf::sim::Error naming the
// path when it cannot be written.
void write_stl(const Mesh& mesh, const std::string& path, double file_unit_m = 1e-3);

struct ObjWriteOptions {
  double file_unit_m = 1e-3;
  // When set, an MTL file is written beside the OBJ (same stem, .mtl) with one material whose
  // map_Kd is this path (written as given: relative paths are relative to the OBJ's folder).
  std::string texture_path;
  bool write_mtl = true;       // write an MTL for Mesh::materials / texture_path if there is any
};

// OBJ with positions (millimetres), UVs (v up, written with 17 significant digits so they
// round-trip exactly through load_model) and faces "v/vt"; usemtl per face material.
void write_obj(const Mesh& mesh, const std::string& path, const ObjWriteOptions& options = {});

}  // namespace tf::sim
