#pragma once
// Luma (Rec. 601 weights, integer) of an 8-bit RGB image: what the tag detector looks at.
#include <cstdint>
#include <vector>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::vision {

inline std::vector<std::uint8_t> grey_of(const sim::Image& rgb) {
  std::vector<std::uint8_t> g(static_cast<size_t>(rgb.width) * rgb.height);
  for (size_t i = 0; i < g.size(); ++i) {
    const std::uint8_t* p = &rgb.rgb[i * 3];
    g[i] = static_cast<std::uint8_t>((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000);
  }
  return g;
}

}  // namespace tf::vision
