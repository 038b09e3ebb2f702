// write_stl (binary) and write_obj (positions, UVs, materials): millimetres in the file.
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace fs = std::filesystem;

namespace tf::sim {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

File open_for_writing(const std::string& path, const char* mode) {
  File f(std::fopen(path.c_str(), mode));
  if (!f) throw Error(path + ": cannot write the file (" + std::strerror(errno) + "); check that the folder exists and is writable");
  return f;
}

void check_faces(const Mesh& mesh, const std::string& path) {
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= mesh.V.rows())
        throw Error(path + ": not written: face " + std::to_string(f) + " references missing vertex " +
                    std::to_string(mesh.F(f, c)) + " (the mesh has " + std::to_string(mesh.V.rows()) + ")");
}

// Decimal text that assimp's fast_atof reads back to the same float: fixed notation where it
// is accurate (assimp multiplies in float after an exponent), 17 significant digits.
void put_real(std::FILE* f, double x) {
  if (x == 0.0 || std::fabs(x) >= 1e-4) std::fprintf(f, " %.17g", x);
  else std::fprintf(f, " %.17e", x);
}

}  // namespace

void write_stl(const Mesh& mesh, const std::string& path, double file_unit_m) {
  check_faces(mesh, path);
  File f = open_for_writing(path, "wb");
  char header[80] = {};
  // Must not start with "solid": readers would take it for ASCII STL.
  std::snprintf(header, sizeof header, "binary STL, millimetres, written by thermoform");
  std::fwrite(header, 1, 80, f.get());
  const std::uint32_t n = static_cast<std::uint32_t>(mesh.F.rows());
  std::fwrite(&n, 4, 1, f.get());
  const double s = 1.0 / file_unit_m;
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(i, 0)), b = mesh.V.row(mesh.F(i, 1)), c = mesh.V.row(mesh.F(i, 2));
    Eigen::Vector3d nrm = (b - a).cross(c - a);
    if (nrm.norm() > 0) nrm.normalize();
    float rec[12];
    for (int k = 0; k < 3; ++k) {
      rec[k] = static_cast<float>(nrm[k]);
      rec[3 + k] = static_cast<float>(a[k] * s);
      rec[6 + k] = static_cast<float>(b[k] * s);
      rec[9 + k] = static_cast<float>(c[k] * s);
    }
    const std::uint16_t attr = 0;
    std::fwrite(rec, sizeof(float), 12, f.get());
    std::fwrite(&attr, 2, 1, f.get());
  }
  if (std::fflush(f.get()) != 0 || std::ferror(f.get()))
    throw Error(path + ": writing the STL failed (" + std::strerror(errno) + "); is the disk full?");
}

void write_obj(const Mesh& mesh, const std::string& path, const ObjWriteOptions& options) {
  check_faces(mesh, path);
  const bool uvs = mesh.has_uvs();
  const fs::path obj_dir = fs::path(path).parent_path();
  const bool single_texture = !options.texture_path.empty();
  const bool has_materials = single_texture || !mesh.materials.empty();
  const bool mtl = options.write_mtl && has_materials;
  const fs::path mtl_path = fs::path(path).replace_extension(".mtl");

  if (mtl) {
    File m = open_for_writing(mtl_path.string(), "w");
    std::fprintf(m.get(), "# written by thermoform\n");
    if (single_texture) {
      std::fprintf(m.get(), "newmtl textured\nKd 1 1 1\nmap_Kd %s\n", options.texture_path.c_str());
    } else {
      for (size_t i = 0; i < mesh.materials.size(); ++i) {
        const Material& mat = mesh.materials[i];
        std::fprintf(m.get(), "newmtl %s\nKd %.6g %.6g %.6g\n", mat.name.empty() ? ("material" + std::to_string(i)).c_str() : mat.name.c_str(),
                     mat.diffuse_rgb.x(), mat.diffuse_rgb.y(), mat.diffuse_rgb.z());
        // A texture that exists as a file: relative to the OBJ's folder when it lies inside
        // it (the pair can be moved together), absolute otherwise.
        std::error_code ec;
        if (!mat.texture_file.empty() && fs::exists(mat.texture_file, ec)) {
          const fs::path abs = fs::absolute(mat.texture_file, ec);
          const fs::path rel = fs::proximate(abs, fs::absolute(obj_dir.empty() ? fs::path(".") : obj_dir), ec);
          const bool inside = !ec && !rel.empty() && *rel.begin() != "..";
          std::fprintf(m.get(), "map_Kd %s\n", (inside ? rel : abs).string().c_str());
        }
      }
    }
  }

  File f = open_for_writing(path, "w");
  std::fprintf(f.get(), "# written by thermoform: millimetres, %lld vertices, %lld faces\n",
               static_cast<long long>(mesh.V.rows()), static_cast<long long>(mesh.F.rows()));
  if (mtl) std::fprintf(f.get(), "mtllib %s\n", mtl_path.filename().string().c_str());
  const double s = 1.0 / options.file_unit_m;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    std::fputs("v", f.get());
    for (int k = 0; k < 3; ++k) put_real(f.get(), mesh.V(i, k) * s);
    std::fputc('\n', f.get());
  }
  if (uvs)
    for (Eigen::Index i = 0; i < mesh.UV.rows(); ++i) {
      std::fputs("vt", f.get());
      put_real(f.get(), mesh.UV(i, 0));
      put_real(f.get(), mesh.UV(i, 1));
      std::fputc('\n', f.get());
    }
  const bool per_face_mat = !single_texture && mtl && mesh.face_material.size() == mesh.F.rows();
  if (single_texture && mtl) std::fputs("usemtl textured\n", f.get());
  int current = -2;
  for (Eigen::Index i = 0; i < mesh.F.rows(); ++i) {
    if (per_face_mat && mesh.face_material[i] != current) {
      current = mesh.face_material[i];
      if (current >= 0 && current < static_cast<int>(mesh.materials.size())) {
        const std::string& nm = mesh.materials[static_cast<size_t>(current)].name;
        std::fprintf(f.get(), "usemtl %s\n", nm.empty() ? ("material" + std::to_string(current)).c_str() : nm.c_str());
      }
    }
    std::fputc('f', f.get());
    for (int c = 0; c < 3; ++c) {
      if (uvs && mesh.FUV(i, c) >= 0) std::fprintf(f.get(), " %d/%d", mesh.F(i, c) + 1, mesh.FUV(i, c) + 1);
      else std::fprintf(f.get(), " %d", mesh.F(i, c) + 1);
    }
    std::fputc('\n', f.get());
  }
  if (std::fflush(f.get()) != 0 || std::ferror(f.get()))
    throw Error(path + ": writing the OBJ failed (" + std::strerror(errno) + "); is the disk full?");
}

}  // namespace tf::sim
