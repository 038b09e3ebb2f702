// thermoform prepare: everything for one textured model (paper §3.4): print, molds, formed
// sheet, preview, thickness map, registration tags and a report.
#include <iostream>
#include <memory>

#include "print_flags.hpp"
#include "tf/host/command.hpp"
#include "tf/host/prepare.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/error.hpp"

namespace {

struct PrepareArgs {
  tf::host::PrepareOptions o;
  double fit_mm = 0;
  std::string background = "#FFFFFF";
  tf::host::PrintFlags print;
};

tf::host::CommandRegistrar reg{
    "prepare",
    "Run the whole pipeline for MODEL: print.png/.pdf, instructions.pdf, mold-negative/positive.stl, formed.obj, "
    "preview.png, thickness.png, stretch.png, trim.svg, registration.json, report.json",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<PrepareArgs>();
      cmd.add_option("MODEL", a->o.model_path, "textured model (mm; OBJ+MTL, glTF, Collada, ...)")->required();
      cmd.add_option("--out", a->o.out_dir, "output folder (created)")->required();
      cmd.add_option("--params", a->o.params_path, "PARAMS.json (see `thermoform params`)");
      cmd.add_option("--dpi", a->o.print.dpi, "print resolution, dots per inch (default 300)");
      cmd.add_option("--triangles", a->o.triangles, "sheet triangles for the simulation (default 10000)");
      cmd.add_option("--fit-mm", a->fit_mm, "scale the model so its largest horizontal extent is this many mm");
      cmd.add_option("--up", a->o.up, "model axis that points up: z (default), y, x, -y, ...");
      cmd.add_option("--background", a->background, "print colour where there is no model, #RRGGBB or R,G,B");
      tf::host::add_print_flags(cmd, a->print);
      cmd.add_option("--max-wall-time-s", a->o.max_wall_time_s, "simulation wall-time limit (0: none)");
      cmd.add_flag("--vent-holes", a->o.mold.vent_holes, "drill vent holes into the positive mold");
      cmd.add_option("--min-wall-fraction", a->o.formability.min_wall_fraction,
                     "thinnest acceptable formed wall as a share of the sheet thickness (default 0.2)")
          ->check(CLI::Range(0.0, 1.0));
      cmd.footer(
          "Exit status: 0 all files written and the part formable; 3 the part cannot be formed as modelled "
          "(too deep or tall, walls under the minimum, webs, folds: see report.json 'formability', the marks "
          "on thickness.png and preview.png) or the simulation stopped early; 4 a mold could not be made or "
          "failed its check and was not written (the other files are); 1 bad input.");
      return [a]() {
        if (a->fit_mm > 0) a->o.fit_mm = a->fit_mm;
        a->o.print.background_rgb = tf::host::parse_colour(a->background, "--background");
        tf::host::apply_print_flags(a->print, a->o.print);
        tf::host::PrepareResult r;
        {
          tf::host::TerminalProgress bar;
          r = tf::host::run_prepare(a->o, bar.fn());
          bar.finish();
        }
        for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
        for (const auto& s : r.stages) std::cout << "  " << s.name << ": " << s.wall_time_s << " s\n";
        if (r.formability.simulated) {
          std::cout << "prepare: minimum sheet thickness " << r.min_thickness_mm << " mm at flat ("
                    << r.min_thickness_flat_mm.x() << ", " << r.min_thickness_flat_mm.y() << ") mm; ";
        } else {
          std::cout << "prepare: not simulated; ";
        }
        std::cout << "wrote " << r.files.size() << " files to " << a->o.out_dir << "\n";
        if (!r.formable) {
          std::cerr << "prepare: the part cannot be formed as modelled (" << r.formability.findings.size()
                    << " findings in report.json 'formability')\n";
        }
        if (!r.mold_error.empty()) return 4;
        return r.simulation_completed && r.formable ? 0 : 3;
      };
    }};

}  // namespace
