#pragma once
// A plain scan of an OBJ's face lines for indices that name vertices / texture coordinates
// the file does not have. assimp refuses such files with a terse message; this says how many
// faces, which index, and how many vertices the file has.
#include <string>

namespace tf::sim {

// "" when every index is in range (or the file cannot be read), else one sentence.
std::string obj_index_diagnostic(const std::string& path);

}  // namespace tf::sim
