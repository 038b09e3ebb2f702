// Texture and print-image I/O: OpenCV imgcodecs first, stb_image for the formats OpenCV 4.6
// lacks (TGA above all: the Collada duck's duckCM.tga). The one STB_IMAGE_IMPLEMENTATION of
// the project lives here.
#include "tf/sim/mesh/image_io.hpp"

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tf/sim/error.hpp"

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

namespace tf::sim {
namespace {

// Any OpenCV image (1, 3 or 4 channels, 8 or 16 bit; BGR order) to an RGB Image.
Image from_cv(const cv::Mat& in, const std::string& source) {
  cv::Mat m = in;
  if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
  else if (m.depth() != CV_8U) m.convertTo(m, CV_8U, 255.0);
  cv::Mat rgb;
  switch (m.channels()) {
    case 1: cv::cvtColor(m, rgb, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGB); break;
    default: throw Error(source + ": image has " + std::to_string(m.channels()) + " channels; use RGB or grey");
  }
  Image img;
  img.width = rgb.cols;
  img.height = rgb.rows;
  img.source_path = source;
  img.rgb.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (int y = 0; y < rgb.rows; ++y)
    std::copy_n(rgb.ptr<std::uint8_t>(y), static_cast<size_t>(img.width) * 3,
                img.rgb.data() + static_cast<size_t>(y) * img.width * 3);
  return img;
}

Image from_stb(stbi_uc* pixels, int w, int h, const std::string& source) {
  Image img;
  img.width = w;
  img.height = h;
  img.source_path = source;
  img.rgb.assign(pixels, pixels + static_cast<size_t>(w) * h * 3);
  stbi_image_free(pixels);
  return img;
}

}  // namespace

Image load_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(path + ": image file not found; check the path (texture paths are relative to the model file)");
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();  // a codec that throws is treated like one that does not know the format
  }
  if (!m.empty()) return from_cv(m, path);
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load(path.c_str(), &w, &h, &n, 3);
  if (!pixels)
    throw Error(path + ": cannot read the image (" + std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") +
                "); convert it to PNG or JPEG");
  return from_stb(pixels, w, h, path);
}

Image decode_image(const std::uint8_t* data, std::size_t size, const std::string& what) {
  if (!data || size == 0) throw Error(what + ": embedded image is empty; re-export the model with its textures");
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(size), CV_8U, const_cast<std::uint8_t*>(data));
    m = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (!m.empty()) return from_cv(m, what);
  int w = 0, h = 0, n = 0;
  stbi_uc* pixels = stbi_load_from_memory(data, static_cast<int>(size), &w, &h, &n, 3);
  if (!pixels)
    throw Error(what + ": cannot decode the embedded image (" +
                std::string(stbi_failure_reason() ? stbi_failure_reason() : "unknown") + "); re-export it as PNG or JPEG");
  return from_stb(pixels, w, h, what);
}

void write_png(const Image& image, const std::string& path) {
  if (image.empty() || image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
    throw Error(path + ": refusing to write an empty or malformed image (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + " px)");
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  bool ok = false;
  try {
    ok = cv::imwrite(path, bgr, {cv::IMWRITE_PNG_COMPRESSION, 6});
  } catch (const cv::Exception& e) {
    throw Error(path + ": cannot write the PNG (" + e.what() + ")");
  }
  if (!ok) throw Error(path + ": cannot write the PNG; check that the folder exists and is writable and the name ends in .png");
}

}  // namespace tf::sim
