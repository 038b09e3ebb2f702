// thermoform simulate: the forming simulation (paper §3.2) of a mold, writing the formed
// sheet (OBJ, overlays the mold file, flat sheet position as UVs), a JSON report and
// optionally a thickness picture.
#include <fstream>
#include <iostream>
#include <memory>

#include "tf/host/command.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/forming/forming_output.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/forming/thickness_map.hpp"

namespace {

struct SimulateArgs {
  std::string mold, params, out, report, thickness_png;
  int triangles = 10000;
  double max_wall_time_s = 0;
  std::string solver = "cholmod";
};

tf::host::CommandRegistrar reg{
    "simulate", "Simulate forming a heated sheet over MOLD: writes the formed sheet, a report and a thickness map",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<SimulateArgs>();
      cmd.add_option("--mold", a->mold, "mold model in millimetres (OBJ, STL or any format assimp reads)")->required();
      cmd.add_option("--params", a->params, "PARAMS.json (see `thermoform params`); default: the paper's parameters");
      cmd.add_option("--triangles", a->triangles, "approximate number of sheet triangles (default 10000)");
      cmd.add_option("--out", a->out, "FORMED.obj: the formed sheet in the mold file's coordinates (mm)")->required();
      cmd.add_option("--report", a->report, "REPORT.json: phases, thickness, contact, termination, parameters");
      cmd.add_option("--thickness-png", a->thickness_png, "PNG colour map of the thickness over the flat sheet, legend in mm");
      cmd.add_option("--max-wall-time-s", a->max_wall_time_s, "stop (and write what there is) after this much wall time; 0: no limit");
      cmd.add_option("--solver", a->solver,
                     "sparse Cholesky: cholmod (supernodal, OpenBLAS; default) or eigen (SimplicialLDLT)")
          ->check(CLI::IsMember({"cholmod", "eigen"}));
      return [a]() {
        const tf::sim::Params params = a->params.empty() ? tf::sim::Params{} : tf::sim::load_params(a->params);
        const tf::sim::Mesh mold = tf::sim::load_model(a->mold);
        tf::sim::SimulationOptions opt;
        opt.target_triangles = a->triangles;
        opt.max_wall_time_s = a->max_wall_time_s;
        opt.use_cholmod = a->solver == "cholmod";
        tf::sim::FormingResult r;
        {
          tf::host::TerminalProgress bar;
          r = tf::sim::simulate_forming(mold, params, opt, bar.fn());
          bar.finish();
        }
        tf::sim::write_formed_obj(r, a->out);
        if (!a->report.empty()) {
          std::ofstream rep(a->report);
          rep << tf::sim::forming_report_json(r, params, opt, a->mold);
          if (!rep) throw tf::sim::Error(a->report + ": cannot write the report (is the folder writable?)");
        }
        if (!a->thickness_png.empty()) tf::sim::write_png(tf::sim::render_thickness_map(r), a->thickness_png);
        std::cout << "simulate: " << r.termination << "; thickness " << r.thickness_m.minCoeff() * 1e3 << " to "
                  << r.thickness_m.maxCoeff() * 1e3 << " mm; " << tf::sim::contact_fraction(r) * 100
                  << " % of the vertices in contact; wrote " << a->out << "\n";
        return r.completed ? 0 : 3;
      };
    }};

}  // namespace
