// thermoform measure: the measured deformation of a formed calibration sheet from its textured
// scan (paper §3.3): MEASURED.json plus the pictures of figure 5 (d)-(f).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "tf/host/command.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/params.hpp"
#include "tf/vision/measure.hpp"

namespace fs = std::filesystem;

namespace {

struct MeasureArgs {
  std::string scan, pattern, layout, mold, params, out, method = "large", flo;
  double grid_mm = 2.0;
};

std::string read_text(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw tf::sim::Error(path + ": cannot read the " + what);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

tf::host::CommandRegistrar reg{
    "measure",
    "Measured sheet deformation from a textured scan of the formed calibration part: ARAP flattening, tag alignment, "
    "colour correction, optical flow -> MEASURED.json",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<MeasureArgs>();
      cmd.add_option("--scan", a->scan, "SCAN.obj: the textured reconstruction of the formed part (one disk, texture showing the pattern)")->required();
      cmd.add_option("--pattern", a->pattern, "pattern.png that was printed on the sheet (`thermoform pattern`)")->required();
      cmd.add_option("--layout", a->layout, "its pattern.json (default: PATTERN with .json)");
      cmd.add_option("--mold", a->mold, "MOLD file the part was formed on: positions come out in its coordinates (as FORMED.obj); "
                                        "without it they stay in the scan's");
      cmd.add_option("--params", a->params, "PARAMS.json the part was formed with (mold_final_height_mm places the clamp plane)");
      cmd.add_option("--out", a->out, "MEASURED.json to write; OUT_flat.png, OUT_pattern.png, OUT_flow.png beside it")->required();
      cmd.add_option("--grid-mm", a->grid_mm, "spacing of the measured points on the flat sheet (default 2)");
      cmd.add_option("--method", a->method, "flow method: large (default), dis, brox (see `thermoform flow --help`)");
      cmd.add_option("--flo", a->flo, "also write the flow field (flat-domain pixels) as Middlebury .flo");
      return [a]() {
        if (!(a->grid_mm > 0)) throw tf::sim::Error("--grid-mm must be a positive spacing in millimetres");
        const tf::sim::Params params = a->params.empty() ? tf::sim::Params{} : tf::sim::load_params(a->params);
        const std::string layout_path = a->layout.empty() ? fs::path(a->pattern).replace_extension(".json").string() : a->layout;
        const tf::vision::PatternLayout layout =
            tf::vision::parse_pattern_json(read_text(layout_path, "pattern layout (write it with `thermoform pattern`)"), layout_path);
        const tf::sim::Image pattern = tf::sim::load_image(a->pattern);
        const tf::sim::Mesh scan = tf::sim::load_model(a->scan);
        std::optional<tf::vision::MoldFrame> frame;
        if (!a->mold.empty()) {
          tf::sim::LoadOptions lo;
          lo.load_textures = false;
          frame = tf::vision::mold_frame(tf::sim::load_model(a->mold, lo), params.mold_final_height_mm);
        }
        tf::vision::MeasureOptions o;
        o.grid_mm = a->grid_mm;
        o.mold_final_height_mm = params.mold_final_height_mm;
        o.flow.method = tf::vision::parse_flow_method(a->method);
        tf::vision::MeasureResult r;
        {
          tf::host::TerminalProgress bar;
          r = tf::vision::measure_scan(scan, pattern, layout, frame, o, bar.fn());
          bar.finish();
        }
        {
          std::ofstream out(a->out);
          out << tf::vision::measured_json(r, a->mold, a->scan, a->pattern);
          if (!out) throw tf::sim::Error(a->out + ": cannot write MEASURED.json");
        }
        const fs::path stem = fs::path(a->out).replace_extension("");
        tf::sim::write_png(r.scan_flat, stem.string() + "_flat.png");
        tf::sim::write_png(r.pattern_aligned, stem.string() + "_pattern.png");
        tf::sim::write_png(r.flow_picture, stem.string() + "_flow.png");
        if (!a->flo.empty()) tf::vision::write_flo(r.flow, a->flo);
        for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
        int confident = 0;
        for (const auto& p : r.points) confident += p.confidence >= 0.5;
        std::cout << "measure: " << r.points.size() << " points (" << confident << " with confidence >= 0.5) in the "
                  << r.frame << " frame; tags " << r.tags_found.size() << "/" << layout.tags.size() << ", colours "
                  << (r.colour_corrected ? "corrected" : "uncorrected") << ", flow " << r.flow_report.seconds << " s; wrote "
                  << a->out << " and " << stem.string() << "_{flat,pattern,flow}.png\n";
        return 0;
      };
    }};

}  // namespace
