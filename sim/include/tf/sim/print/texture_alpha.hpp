#pragma once
// The alpha channels of a model's textures, for the print's clear windows (docs/print-image.md):
// tf::sim::Image is RGB, so the alpha is read here, from the same files the model's materials
// name, and kept beside the textures.
#include <cstdint>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// One alpha channel (width * height, row-major, 255 opaque) per image of Mesh::textures, empty
// where the image has none, is opaque everywhere, or is embedded in the model file (glTF
// binaries: its alpha is not read). A file that no longer matches the loaded texture's size
// is skipped (empty).
using AlphaChannel = std::vector<std::uint8_t>;
std::vector<AlphaChannel> load_texture_alpha(const Mesh& model);

}  // namespace tf::sim
