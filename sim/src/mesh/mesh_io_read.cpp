// load_model: any format assimp reads into one welded, triangulated tf::sim::Mesh in metres.
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/texture.h>

#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <assimp/Importer.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <unordered_map>
#include <sstream>
#include <vector>

#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "mesh/mesh_io_obj_scan.hpp"

namespace fs = std::filesystem;

namespace tf::sim {
namespace {

void check_file_readable(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw Error(path + ": model file not found; check the path");
  if (fs::is_directory(st)) throw Error(path + ": is a folder, not a model file; name the model file inside it");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the model file (check its read permission)");
  if (fs::file_size(path, ec) == 0 && !ec)
    throw Error(path + ": the model file is empty (0 bytes); export the model again");
}

std::string lower_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Texture names in model files come with Windows separators, file:// prefixes or absolute
// paths from the exporting machine; look beside the model when the named place is empty.
std::string resolve_texture(const std::string& named, const fs::path& model_dir) {
  std::string n = named;
  for (auto& c : n)
    if (c == '\\') c = '/';
  if (n.rfind("file://", 0) == 0) n = n.substr(7);
  fs::path p(n);
  fs::path candidate = p.is_absolute() ? p : model_dir / p;
  std::error_code ec;
  if (fs::exists(candidate, ec)) return candidate.lexically_normal().string();
  const fs::path beside = model_dir / p.filename();
  if (fs::exists(beside, ec)) return beside.lexically_normal().string();
  return candidate.lexically_normal().string();
}

Image image_from_embedded(const aiTexture& t, const std::string& what) {
  if (t.mHeight == 0)  // compressed file bytes (PNG, JPEG, ...), mWidth is the byte count
    return decode_image(reinterpret_cast<const std::uint8_t*>(t.pcData), t.mWidth, what);
  Image img;  // raw aiTexel (b, g, r, a) rows
  img.width = static_cast<int>(t.mWidth);
  img.height = static_cast<int>(t.mHeight);
  img.source_path = what;
  img.rgb.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t i = 0; i < static_cast<size_t>(img.width) * img.height; ++i) {
    img.rgb[3 * i + 0] = t.pcData[i].r;
    img.rgb[3 * i + 1] = t.pcData[i].g;
    img.rgb[3 * i + 2] = t.pcData[i].b;
  }
  return img;
}

void read_materials(const aiScene& scene, const std::string& path, const LoadOptions& opt, Mesh& mesh) {
  const fs::path model_dir = fs::path(path).parent_path();
  std::map<std::string, int> texture_by_file;  // one Image per distinct file
  for (unsigned mi = 0; mi < scene.mNumMaterials; ++mi) {
    const aiMaterial& am = *scene.mMaterials[mi];
    Material m;
    aiString name;
    if (am.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
    aiColor4D c;
    if (am.Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS || am.Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS)
      m.diffuse_rgb = Eigen::Vector3d(c.r, c.g, c.b);
    aiString tex;
    const bool has_tex = am.GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS ||
                         am.GetTexture(aiTextureType_BASE_COLOR, 0, &tex) == AI_SUCCESS;
    if (has_tex && tex.length > 0) {
      m.texture_path = tex.C_Str();
      const aiTexture* embedded = scene.GetEmbeddedTexture(tex.C_Str());
      m.texture_file = embedded ? path + " (embedded " + m.texture_path + ")" : resolve_texture(m.texture_path, model_dir);
      if (opt.load_textures) {
        auto it = texture_by_file.find(m.texture_file);
        if (it != texture_by_file.end()) {
          m.texture = it->second;
        } else {
          std::error_code ec;
          if (!embedded && !fs::is_regular_file(m.texture_file, ec)) {
            m.texture_error = "file not found: " + m.texture_file;
          } else {
            try {
              Image img = embedded ? image_from_embedded(*embedded, m.texture_file) : load_image(m.texture_file);
              m.texture = static_cast<int>(mesh.textures.size());
              mesh.textures.push_back(std::move(img));
              texture_by_file[m.texture_file] = m.texture;
            } catch (const Error& e) {
              m.texture_error = e.what();
            }
          }
        }
      }
    }
    mesh.materials.push_back(std::move(m));
  }
}

// Welding key: the bit patterns of the coordinates, so that NaN and Inf corners of one file
// vertex weld too (validation then counts file vertices, not face corners); -0 becomes +0.
using PositionKey = std::array<std::uint64_t, 3>;
PositionKey position_key(const std::array<double, 3>& x) {
  PositionKey k{};
  for (int i = 0; i < 3; ++i) {
    const double v = x[i] + 0.0;
    std::memcpy(&k[i], &v, sizeof v);
  }
  return k;
}
struct PositionKeyHash {
  size_t operator()(const PositionKey& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (std::uint64_t v : k) h = (h ^ v) * 0xff51afd7ed558ccdull, h ^= h >> 32;
    return static_cast<size_t>(h);
  }
};

void read_geometry(const aiScene& scene, double unit_m, bool weld_positions, Mesh& mesh) {
  std::vector<std::array<double, 3>> positions;
  std::vector<std::array<double, 2>> uvs;
  std::vector<std::array<int, 3>> faces, face_uvs;
  std::vector<int> face_mat;
  std::unordered_map<PositionKey, int, PositionKeyHash> weld;
  bool any_uv = false;
  size_t corners = 0;
  for (unsigned k = 0; k < scene.mNumMeshes; ++k) corners += scene.mMeshes[k]->mNumVertices;
  if (weld_positions) weld.reserve(corners);
  for (unsigned k = 0; k < scene.mNumMeshes; ++k) {
    const aiMesh& am = *scene.mMeshes[k];
    std::vector<int> vmap(am.mNumVertices);
    for (unsigned i = 0; i < am.mNumVertices; ++i) {
      const aiVector3D& p = am.mVertices[i];
      const std::array<double, 3> x{p.x * unit_m, p.y * unit_m, p.z * unit_m};
      if (weld_positions) {
        auto [it, inserted] = weld.try_emplace(position_key(x), static_cast<int>(positions.size()));
        if (inserted) positions.push_back(x);
        vmap[i] = it->second;
      } else {
        vmap[i] = static_cast<int>(positions.size());
        positions.push_back(x);
      }
    }
    const bool has_uv = am.HasTextureCoords(0);
    const int uv_base = static_cast<int>(uvs.size());
    if (has_uv) {
      any_uv = true;
      for (unsigned i = 0; i < am.mNumVertices; ++i)
        uvs.push_back({am.mTextureCoords[0][i].x, am.mTextureCoords[0][i].y});
    }
    for (unsigned f = 0; f < am.mNumFaces; ++f) {
      const aiFace& af = am.mFaces[f];
      if (af.mNumIndices != 3) continue;  // points and lines left by the triangulation
      std::array<int, 3> tri{}, tuv{-1, -1, -1};
      for (int c = 0; c < 3; ++c) {
        const unsigned idx = af.mIndices[c];
        tri[c] = idx < am.mNumVertices ? vmap[idx] : -1;
        if (has_uv && idx < am.mNumVertices) tuv[c] = uv_base + static_cast<int>(idx);
      }
      faces.push_back(tri);
      face_uvs.push_back(tuv);
      face_mat.push_back(static_cast<int>(am.mMaterialIndex));
    }
  }
  mesh.V.resize(static_cast<Eigen::Index>(positions.size()), 3);
  for (size_t i = 0; i < positions.size(); ++i)
    mesh.V.row(static_cast<Eigen::Index>(i)) << positions[i][0], positions[i][1], positions[i][2];
  mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i)
    mesh.F.row(static_cast<Eigen::Index>(i)) << faces[i][0], faces[i][1], faces[i][2];
  if (any_uv) {
    mesh.UV.resize(static_cast<Eigen::Index>(uvs.size()), 2);
    for (size_t i = 0; i < uvs.size(); ++i) mesh.UV.row(static_cast<Eigen::Index>(i)) << uvs[i][0], uvs[i][1];
    mesh.FUV.resize(static_cast<Eigen::Index>(faces.size()), 3);
    for (size_t i = 0; i < faces.size(); ++i)
      mesh.FUV.row(static_cast<Eigen::Index>(i)) << face_uvs[i][0], face_uvs[i][1], face_uvs[i][2];
  }
  if (!mesh.materials.empty()) {
    mesh.face_material.resize(static_cast<Eigen::Index>(face_mat.size()));
    for (size_t i = 0; i < face_mat.size(); ++i) mesh.face_material[static_cast<Eigen::Index>(i)] = face_mat[i];
  }
}

}  // namespace

FormatConvention format_convention(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".dae" || ext == ".zae" || ext == ".gltf" || ext == ".glb") return {1.0, 'y'};
  return {1e-3, 'z'};
}

Mesh load_model(const std::string& path, const LoadOptions& options) {
  check_file_readable(path);
  Assimp::Importer importer;
  const std::string ext = lower_extension(path);
  if (ext.empty() || !importer.IsExtensionSupported(ext))
    throw Error(path + ": '" + ext + "' is not a model format assimp reads; export as OBJ, glTF (.gltf/.glb), " +
                "Collada (.dae), PLY or STL");
  // Keep the point/line primitives out, and leave degenerate faces in: validate_mesh names them.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_PreTransformVertices | aiProcess_SortByPType;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene) {
    std::string why = importer.GetErrorString();
    if (ext == ".obj") {
      // assimp rejects an OBJ whose faces name vertices it does not have with a terse message;
      // count them ourselves so the user learns which and how many.
      const std::string diag = obj_index_diagnostic(path);
      if (!diag.empty()) throw Error(path + ": " + diag);
    }
    throw Error(path + ": assimp cannot read this model (" + why + "); check that the file is complete and " +
                "of the format its extension says, or re-export it as OBJ or STL");
  }
  Mesh mesh;
  mesh.source_path = path;
  read_materials(*scene, path, options, mesh);
  const double unit_m = options.file_unit_m > 0 ? options.file_unit_m : format_convention(path).file_unit_m;
  read_geometry(*scene, unit_m, options.weld, mesh);
  return mesh;
}

}  // namespace tf::sim
