#include "mesh/mesh_io_obj_scan.hpp"

#include <fstream>
#include <sstream>

namespace tf::sim {

std::string obj_index_diagnostic(const std::string& path) {
  std::ifstream in(path);
  if (!in) return "";
  long nv = 0, nvt = 0, bad_faces = 0, bad_uv_faces = 0, first_line = 0;
  long example_index = 0, example_uv_index = 0, line_no = 0, example_nv = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") ++nv;
    else if (tag == "vt") ++nvt;
    else if (tag == "f") {
      bool bad = false, bad_uv = false;
      std::string corner;
      while (ls >> corner) {
        // v, v/vt, v//vn, v/vt/vn; negative indices count back from the latest element.
        const auto s1 = corner.find('/');
        long vi = std::atol(corner.substr(0, s1).c_str());
        if (vi < 0) vi = nv + 1 + vi;
        if (vi < 1 || vi > nv) {
          if (!bad && bad_faces == 0) { example_index = std::atol(corner.substr(0, s1).c_str()); first_line = line_no; example_nv = nv; }
          bad = true;
        }
        if (s1 != std::string::npos && s1 + 1 < corner.size() && corner[s1 + 1] != '/') {
          const auto s2 = corner.find('/', s1 + 1);
          long ti = std::atol(corner.substr(s1 + 1, s2 == std::string::npos ? std::string::npos : s2 - s1 - 1).c_str());
          if (ti < 0) ti = nvt + 1 + ti;
          if (ti < 1 || ti > nvt) {
            if (!bad_uv && bad_uv_faces == 0) example_uv_index = ti;
            bad_uv = true;
          }
        }
      }
      bad_faces += bad;
      bad_uv_faces += bad_uv;
    }
  }
  std::ostringstream msg;
  if (bad_faces > 0) {
    msg << bad_faces << (bad_faces == 1 ? " face references" : " faces reference") << " a missing vertex (e.g. vertex "
        << example_index << " on line " << first_line << ", where only " << example_nv
        << " vertices are defined): fix or re-export the model";
  } else if (bad_uv_faces > 0) {
    msg << bad_uv_faces << (bad_uv_faces == 1 ? " face references" : " faces reference")
        << " a missing texture coordinate (e.g. vt " << example_uv_index << "; the file defines " << nvt
        << "): fix or re-export the model";
  }
  return msg.str();
}

}  // namespace tf::sim
