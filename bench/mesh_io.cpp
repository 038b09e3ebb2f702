// Times model import and validation: the Collada duck (with and without decoding its TGA
// texture), a fine hemisphere written as binary STL and as OBJ and read back (welding on and
// off: the weld's share), and validate_mesh on it.
// Usage: bench_mesh_io [segments=512] [repeats=9]. Prints medians in milliseconds.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "tf/sim/mold/example_molds.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/mesh_validate.hpp"

using namespace tf::sim;
using Clock = std::chrono::steady_clock;

namespace {

double median_ms(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto a = Clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int segments = argc > 1 ? std::atoi(argv[1]) : 512;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 9;
  if (segments < 3 || repeats < 1) {
    std::fprintf(stderr, "usage: bench_mesh_io [segments>=3] [repeats>=1]\n");
    return 2;
  }
  const auto dir = std::filesystem::temp_directory_path() / ("bench_mesh_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const Mesh h = make_hemisphere_mold(0.05, segments, segments / 4);
  const std::string stl = (dir / "h.stl").string(), obj = (dir / "h.obj").string();
  write_stl(h, stl);
  write_obj(h, obj);
  std::printf("hemisphere: %d vertices, %d faces; %d repeats, medians\n", h.num_vertices(), h.num_faces(), repeats);
  std::printf("write_stl            %9.2f ms\n", median_ms(repeats, [&] { write_stl(h, stl); }));
  std::printf("write_obj            %9.2f ms\n", median_ms(repeats, [&] { write_obj(h, obj); }));
  std::printf("load STL, welded     %9.2f ms\n", median_ms(repeats, [&] { load_model(stl); }));
  std::printf("load STL, no weld    %9.2f ms\n", median_ms(repeats, [&] { load_model(stl, {.file_unit_m = 0, .load_textures = true, .weld = false}); }));
  std::printf("load OBJ, welded     %9.2f ms\n", median_ms(repeats, [&] { load_model(obj); }));
  const Mesh loaded = load_model(stl);
  std::printf("validate_mesh        %9.2f ms\n", median_ms(repeats, [&] { validate_mesh(loaded); }));
  const char* duck = "/usr/share/assimp/models/Collada/duck.dae";
  if (std::filesystem::exists(duck)) {
    std::printf("duck.dae + TGA       %9.2f ms\n", median_ms(repeats, [&] { load_model(duck); }));
    std::printf("duck.dae, no texture %9.2f ms\n", median_ms(repeats, [&] { load_model(duck, {.file_unit_m = 0, .load_textures = false, .weld = true}); }));
  }
  std::filesystem::remove_all(dir);
  return 0;
}
