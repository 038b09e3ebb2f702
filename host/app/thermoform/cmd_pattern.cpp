// thermoform pattern: the calibration pattern (paper §3.3, figure 5 (a)) and its layout.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "tf/host/command.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/params.hpp"
#include "tf/vision/calibration_pattern.hpp"

namespace {

struct PatternArgs {
  std::string out, layout, params;
  double dpi = 150;
  std::uint64_t seed = 1;
};

tf::host::CommandRegistrar reg{
    "pattern",
    "Calibration pattern at the sheet's size: multi-scale RGB noise, a 24-patch colour checker, corner AprilTags; "
    "pattern.json beside it",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<PatternArgs>();
      cmd.add_option("--out", a->out, "pattern.png to write (the layout goes to pattern.json beside it)")->required();
      cmd.add_option("--dpi", a->dpi, "resolution, dots per inch (default 150)");
      cmd.add_option("--seed", a->seed, "seed of the noise (default 1)");
      cmd.add_option("--params", a->params, "PARAMS.json: sheet size and clamp overlap (default: the defaults)");
      cmd.add_option("--layout", a->layout, "where to write the layout (default: OUT with .json)");
      return [a]() {
        const tf::sim::Params params = a->params.empty() ? tf::sim::Params{} : tf::sim::load_params(a->params);
        tf::vision::PatternOptions o;
        o.sheet_width_mm = params.sheet_width_mm;
        o.sheet_length_mm = params.sheet_length_mm;
        o.clamp_overlap_mm = params.clamp_overlap_mm;
        o.dpi = a->dpi;
        o.seed = a->seed;
        const tf::vision::PatternLayout L = tf::vision::pattern_layout(o);
        tf::sim::write_png(tf::vision::render_pattern(L, o), a->out);
        const std::string layout = a->layout.empty() ? std::filesystem::path(a->out).replace_extension(".json").string() : a->layout;
        std::ofstream(layout) << tf::vision::pattern_json(L);
        if (!std::ifstream(layout)) throw tf::sim::Error(layout + ": cannot write the layout");
        const auto& f = L.forming_area;
        std::cout << "pattern: " << L.geometry.width_px << " x " << L.geometry.height_px << " px at " << o.dpi << " DPI for a "
                  << o.sheet_width_mm << " x " << o.sheet_length_mm << " mm sheet; the mold must stand inside x "
                  << f.x0 << ".." << f.x1 << ", y " << f.y0 << ".." << f.y1 << " mm; wrote " << a->out << " and " << layout
                  << "\n";
        return 0;
      };
    }};

}  // namespace
