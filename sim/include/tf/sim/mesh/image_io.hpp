#pragma once
// Reading and writing texture and print images. OpenCV's imgcodecs reads PNG/JPEG/TIFF/BMP/...;
// what OpenCV 4.6 cannot read (TGA, PSD, GIF, HDR) falls back to stb_image. OpenCV stays
// inside image_io.cpp so that this header and tf::sim::Image remain free of it.
#include <cstddef>
#include <cstdint>
#include <string>

#include "tf/sim/mesh/mesh.hpp"

namespace tf::sim {

// Loads any image OpenCV or stb_image reads as 8-bit RGB (alpha dropped, grey expanded,
// 16-bit scaled down). Throws tf::sim::Error naming the path when it is missing or unreadable.
Image load_image(const std::string& path);

// Decodes an image held in memory (a glTF binary's embedded texture); `what` names it in
// error messages ("model.glb: embedded texture *0").
Image decode_image(const std::uint8_t* data, std::size_t size, const std::string& what);

// Writes an 8-bit RGB PNG (through OpenCV); creates nothing else. Throws tf::sim::Error naming
// the path when the image is empty or the file cannot be written.
void write_png(const Image& image, const std::string& path);

}  // namespace tf::sim
