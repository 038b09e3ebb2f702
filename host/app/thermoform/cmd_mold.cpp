// thermoform mold: the negative mold (PLA print for gypsum casting) of a model, optionally the
// positive mold (printed directly in a heat-resistant material) with vent holes, and the
// undercut report with its picture (paper §3.1, §3.4 step 3).
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "tf/host/command.hpp"
#include "tf/host/terminal_progress.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/close_surface.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mold/mold.hpp"
#include "tf/sim/mesh/placement.hpp"

namespace {

struct MoldArgs {
  std::string model, out, positive, undercut_png, report, up = "z";
  double wall_mm = tf::sim::MoldOptions{}.wall_thickness_mm;
  double base_mm = tf::sim::MoldOptions{}.base_thickness_mm;
  double margin_mm = tf::sim::MoldOptions{}.margin_mm;
  double vent_mm = tf::sim::MoldOptions{}.vent_diameter_mm;
  double vent_depth_mm = tf::sim::MoldOptions{}.vent_min_depth_mm;
  double fit_mm = 0;
  double cut_base_mm = -1;
  bool vents = false;
  bool no_repair = false;
};

void print_result(const char* what, const std::string& path, const tf::sim::MoldResult& r) {
  std::cout << what << ": " << path << " (" << r.mesh.num_faces() << " triangles, " << r.volume_m3 * 1e6
            << " cm³ of material)\n";
  for (const auto& s : r.repairs) std::cout << "  repaired: " << s << "\n";
  for (const auto& s : r.warnings) std::cout << "  warning: " << s << "\n";
}

nlohmann::json mold_json(const std::string& path, const tf::sim::MoldResult& r) {
  nlohmann::json j;
  j["file"] = path;
  j["triangles"] = r.mesh.num_faces();
  j["volume_mm3"] = r.volume_m3 * 1e9;
  j["repairs"] = r.repairs;
  j["warnings"] = r.warnings;
  nlohmann::json vents = nlohmann::json::array();
  for (const auto& v : r.vents) {
    vents.push_back({{"low_point_mm", {v.low_point.x() * 1e3, v.low_point.y() * 1e3, v.low_point.z() * 1e3}},
                     {"pit_depth_mm", v.pit_depth * 1e3},
                     {"length_mm", v.length * 1e3}});
  }
  j["vents"] = vents;
  nlohmann::json T = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    T.push_back({r.model_to_mold(i, 0), r.model_to_mold(i, 1), r.model_to_mold(i, 2),
                 r.model_to_mold(i, 3) * (i < 3 ? 1e3 : 1.0)});
  }
  j["model_to_mold_mm"] = T;
  return j;
}

tf::host::CommandRegistrar reg{
    "mold", "Negative mold (PLA + gypsum) of MODEL, optional positive mold with vents, and the undercut report",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<MoldArgs>();
      cmd.add_option("MODEL", a->model, "model in millimetres (OBJ, STL or any format assimp reads)")->required();
      cmd.add_option("--out", a->out, "negative mold as binary STL (mm), pour opening facing up")->required();
      cmd.add_option("--positive", a->positive, "also write the positive mold (model on a base plate) as binary STL");
      cmd.add_option("--wall-mm", a->wall_mm, "negative mold: wall around the cavity (default 3)");
      cmd.add_option("--base-mm", a->base_mm,
                     "negative mold: floor above the model's top; positive mold: base plate thickness (default 3)");
      cmd.add_option("--margin-mm", a->margin_mm, "positive mold: base plate beyond the footprint (default 5)");
      cmd.add_flag("--vents", a->vents, "positive mold: drill vent holes from the pits (trapped-air low points)");
      cmd.add_option("--vent-mm", a->vent_mm, "vent hole diameter (default 1)");
      cmd.add_option("--vent-min-depth-mm", a->vent_depth_mm, "pits shallower than this get no vent (default 0.5)");
      cmd.add_option("--undercut-png", a->undercut_png, "picture of the undercuts (red) from above and below");
      cmd.add_option("--fit-mm", a->fit_mm, "scale the model so its largest horizontal extent is this many mm");
      cmd.add_option("--cut-base-mm", a->cut_base_mm,
                     "cut the model flat this far above its lowest point; default: only models without a flat "
                     "base, 2 % of their height (at least 0.5 mm); 0: never");
      cmd.add_option("--up", a->up, "model axis that points up: z (default), y, x, -y, ...");
      cmd.add_option("--report", a->report, "REPORT.json: undercuts, repairs, warnings, vents");
      cmd.add_flag("--no-repair", a->no_repair, "refuse open or self-intersecting models instead of repairing them");
      cmd.footer("Open models: one rim (a relief, terrain, face or front scan) is closed by a skirt straight down to "
                 "the base plane and a flat bottom, small holes are filled, anything else is refused with the "
                 "reason. Every mold is checked (closed, outward, no self-intersections, volume) before it is "
                 "written. Exit status: 0 written; 4 a mold failed and was not written; 1 bad input.");
      return [a]() {
        tf::sim::Mesh model = tf::sim::load_model(a->model);
        tf::sim::PlacementOptions place;
        place.up = a->up;
        if (a->fit_mm != 0) {
          if (!(a->fit_mm > 0)) throw tf::sim::Error("--fit-mm must be a positive size in millimetres");
          place.fit_m = a->fit_mm * 1e-3;
        }
        const tf::sim::Placement p = tf::sim::place_on_platform(model, place);
        const Eigen::Vector3d size = p.after.size() * 1e3;
        std::cout << "model: " << a->model << ", " << model.num_faces() << " triangles, placed "
                  << size.x() << " x " << size.y() << " x " << size.z() << " mm (scale " << p.scale << ")\n";

        tf::sim::MoldOptions o;
        o.wall_thickness_mm = a->wall_mm;
        o.base_thickness_mm = a->base_mm;
        o.margin_mm = a->margin_mm;
        o.vent_holes = a->vents;
        o.vent_diameter_mm = a->vent_mm;
        o.vent_min_depth_mm = a->vent_depth_mm;
        o.repair = !a->no_repair;
        o.base_cut_mm = a->cut_base_mm;
        if (a->vents && a->positive.empty()) {
          std::cout << "  note: --vents applies to the positive mold; add --positive FILE to get one\n";
        }

        const tf::sim::SurfaceClosing closing = tf::sim::close_open_surface(model);
        std::cout << "surface: " << tf::sim::surface_kind_name(closing.kind)
                  << (closing.message.empty() ? "" : " (" + closing.message + ")") << "\n";

        // Each mold is checked before it is written (mold.hpp); one that fails is not written,
        // the reason is printed, the other is still made, and the command exits 4.
        nlohmann::json rep;
        int failed = 0;
        const auto one_mold = [&](const char* what, const std::string& path, const char* key, auto make) {
          try {
            tf::sim::MoldResult m;
            {
              tf::host::TerminalProgress bar;
              m = make(model, o, bar.fn());
              bar.finish();
            }
            tf::sim::write_stl(m.mesh, path);
            print_result(what, path, m);
            for (const auto& v : m.vents) {
              std::printf("  vent at (%.1f, %.1f) mm, pit %.2f mm deep, %.1f mm long\n", v.low_point.x() * 1e3,
                          v.low_point.y() * 1e3, v.pit_depth * 1e3, v.length * 1e3);
            }
            rep[key] = mold_json(path, m);
          } catch (const tf::sim::Error& e) {
            ++failed;
            std::cerr << "thermoform: error: " << what << " not written: " << e.what() << "\n";
            rep[key] = {{"file", path}, {"error", e.what()}};
          }
        };
        one_mold("negative mold", a->out, "negative_mold",
                 [](auto&&... x) { return tf::sim::make_negative_mold(x...); });
        if (!a->positive.empty()) {
          one_mold("positive mold", a->positive, "positive_mold",
                   [](auto&&... x) { return tf::sim::make_positive_mold(x...); });
        }

        const tf::sim::UndercutReport u = tf::sim::find_undercuts(model);
        std::printf("undercuts: %d faces, %.1f mm² (%.1f mm² facing down, %.1f mm² under overhangs); "
                    "%.1f mm² of walls without draft\n",
                    u.undercut_faces, u.undercut_area_mm2, u.facing_down_area_mm2, u.occluded_area_mm2,
                    u.zero_draft_area_mm2);
        if (u.undercut_faces > 0) {
          std::cout << "  warning: the sheet cannot reach the undercut faces and will lock on overhangs; "
                       "the replica will not show them\n";
        }
        rep["undercuts"] = {{"undercut_faces", u.undercut_faces},
                            {"undercut_area_mm2", u.undercut_area_mm2},
                            {"facing_down_area_mm2", u.facing_down_area_mm2},
                            {"occluded_area_mm2", u.occluded_area_mm2},
                            {"zero_draft_area_mm2", u.zero_draft_area_mm2},
                            {"reachable_area_mm2", u.reachable_area_mm2},
                            {"base_area_mm2", u.base_area_mm2}};
        if (!a->undercut_png.empty()) {
          tf::sim::write_undercut_png(model, u, a->undercut_png);
          std::cout << "undercut picture: " << a->undercut_png << "\n";
        }
        if (!a->report.empty()) {
          std::ofstream f(a->report);
          f << rep.dump(2) << "\n";
          if (!f) throw tf::sim::Error(a->report + ": cannot write the report (is the folder writable?)");
        }
        return failed > 0 ? 4 : 0;
      };
    }};

}  // namespace
