// texture_alpha.hpp: OpenCV reads the alpha of PNG/TIFF/WebP; stb_image that of TGA and PSD
// (the formats OpenCV 4.6 lacks, as in image_io.cpp, which holds stb's implementation).
#include "tf/sim/print/texture_alpha.hpp"

#include <stb/stb_image.h>

#include <algorithm>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace tf::sim {

namespace {

AlphaChannel read_alpha(const std::string& path, int w, int h) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::is_regular_file(path, ec)) return {};
  AlphaChannel a;
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    m.release();
  }
  if (!m.empty()) {
    if (m.channels() != 4 || m.cols != w || m.rows != h) return {};
    cv::Mat ch;
    cv::extractChannel(m, ch, 3);
    if (ch.depth() == CV_16U) ch.convertTo(ch, CV_8U, 1.0 / 257.0);
    else if (ch.depth() != CV_8U) ch.convertTo(ch, CV_8U, 255.0);
    a.resize(static_cast<size_t>(w) * h);
    for (int y = 0; y < h; ++y) std::copy_n(ch.ptr<std::uint8_t>(y), w, a.data() + static_cast<size_t>(y) * w);
  } else {
    int sw = 0, sh = 0, n = 0;
    stbi_uc* px = stbi_load(path.c_str(), &sw, &sh, &n, 4);
    if (!px) return {};
    if ((n == 2 || n == 4) && sw == w && sh == h) {
      a.resize(static_cast<size_t>(w) * h);
      for (size_t i = 0; i < a.size(); ++i) a[i] = px[4 * i + 3];
    }
    stbi_image_free(px);
  }
  if (std::all_of(a.begin(), a.end(), [](std::uint8_t v) { return v == 255; })) a.clear();
  return a;
}

}  // namespace

std::vector<AlphaChannel> load_texture_alpha(const Mesh& model) {
  std::vector<AlphaChannel> out(model.textures.size());
  std::vector<char> done(model.textures.size(), 0);
  for (const Material& mat : model.materials) {
    const int t = mat.texture;
    if (t < 0 || t >= static_cast<int>(model.textures.size()) || done[t]) continue;
    done[t] = 1;
    out[t] = read_alpha(mat.texture_file, model.textures[t].width, model.textures[t].height);
  }
  return out;
}

}  // namespace tf::sim
