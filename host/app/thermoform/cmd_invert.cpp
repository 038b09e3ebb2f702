// thermoform invert: the print image for a formed sheet and its model (paper §3.4 step 2).
#include <filesystem>
#include <iostream>
#include <memory>

#include "print_flags.hpp"
#include "tf/host/command.hpp"
#include "tf/host/prepare_placement.hpp"
#include "tf/host/prepare_print.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/placement.hpp"

namespace {

struct InvertArgs {
  std::string formed, model, out, pdf, registration, params, background = "#FFFFFF";
  double dpi = 300;
  bool no_marks = false, no_tags = false;
  double max_gap_mm = 2.0;
  std::string up = "z";
  double fit_mm = 0;
  tf::host::PrintFlags print;
  std::string stretch_png, trim_svg, instructions;
};

tf::host::CommandRegistrar reg{
    "invert", "Print image of MODEL for a formed sheet (FORMED.obj from `thermoform simulate` or prepare's formed.obj): PNG, PDF, tags",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<InvertArgs>();
      cmd.add_option("--formed", a->formed, "FORMED.obj: formed sheet (mm) with the flat sheet position (mm) as UVs")->required();
      cmd.add_option("--model", a->model, "the textured model, in the same coordinates as FORMED.obj (mm)")->required();
      cmd.add_option("--up", a->up,
                     "model axis that points up, as given to `thermoform prepare` (default z); FORMED.obj gets "
                     "the same placement");
      cmd.add_option("--fit-mm", a->fit_mm,
                     "as given to `thermoform prepare`: the model's largest horizontal extent in mm on the "
                     "sheet (FORMED.obj from prepare is in MODEL's own coordinates and scale)");
      cmd.add_option("--out", a->out, "print.png to write (DPI stored in the file)")->required();
      cmd.add_option("--dpi", a->dpi, "print resolution, dots per inch (default 300)");
      cmd.add_option("--pdf", a->pdf, "also write a PDF page of the sheet's exact size (print at 100 %)");
      cmd.add_option("--registration", a->registration, "also write registration.json (tag ids and centres in mm)");
      cmd.add_option("--params", a->params, "PARAMS.json: sheet size and clamp overlap (default: the defaults)");
      cmd.add_option("--background", a->background, "colour of the sheet where there is no model, #RRGGBB or R,G,B");
      cmd.add_option("--max-gap-mm", a->max_gap_mm, "largest sheet-to-model distance that counts as contact (default 2)");
      cmd.add_flag("--no-marks", a->no_marks, "leave out the clamp line and crop marks");
      cmd.add_flag("--no-tags", a->no_tags, "leave out the registration tags");
      tf::host::add_print_flags(cmd, a->print);
      cmd.add_option("--stretch-map", a->stretch_png, "also write the stretch map (area ratio per print pixel) as a PNG");
      cmd.add_option("--trim-svg", a->trim_svg, "also write the trim line as an SVG (mm, the sheet seen from above)");
      cmd.add_option("--instructions", a->instructions, "also write the one-page instruction sheet (PDF)");
      return [a]() {
        const tf::sim::Params params = a->params.empty() ? tf::sim::Params{} : tf::sim::load_params(a->params);
        tf::host::PrintLayoutOptions o;
        o.dpi = a->dpi;
        o.background_rgb = tf::host::parse_colour(a->background, "--background");
        o.marks = !a->no_marks;
        o.tags = !a->no_tags;
        o.max_gap_mm = a->max_gap_mm;
        tf::host::apply_print_flags(a->print, o);
        tf::sim::PlacementOptions place;
        place.up = a->up;
        if (a->fit_mm != 0) {
          if (!(a->fit_mm > 0)) throw tf::sim::Error("--fit-mm must be a positive size in millimetres");
          place.fit_m = a->fit_mm * 1e-3;
        }
        tf::host::LaidOutPrint p;
        {
          tf::host::TerminalProgress bar;
          p = tf::host::invert_formed_file(a->formed, a->model, place, params, o, bar.fn());
          bar.finish();
        }
        tf::host::write_print_files(p, params, o,
                                    {a->out, a->pdf, a->registration, a->stretch_png, a->trim_svg, a->instructions,
                                     std::filesystem::path(a->model).filename().string()});
        for (const auto& w : p.warnings) std::cerr << "warning: " << w << "\n";
        const auto& g = p.print.geometry;
        std::cout << "invert: " << g.width_px << " x " << g.height_px << " px at " << g.dpi << " DPI"
                  << (o.mirrored() ? " (mirrored for transfer paper)" : " (direct, not mirrored)") << ", " << p.tags.size() << " tags, "
                  << p.print.report.unreached_faces << " model faces not reached, " << p.print.report.clear_print_area_mm2
                  << " mm^2 clear, stretch up to " << p.stretch.max_ratio << "x, trim line " << p.trim.flat_length_mm
                  << " mm; wrote " << a->out << "\n";
        return 0;
      };
    }};

}  // namespace
