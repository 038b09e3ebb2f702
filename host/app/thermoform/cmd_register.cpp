// thermoform register: where the print on the clamped sheet sits relative to where the mold
// expects it, from one camera image (docs/registration.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "tf/host/command.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/registration.hpp"

namespace {

struct RegisterArgs {
  std::string image, camera, frame, sheet, out, overlay;
  double tolerance_mm = 0;
  bool ignore_heights = false;
};

tf::host::CommandRegistrar reg{
    "register",
    "Measure the sheet's offset from the mold in a camera image (AprilTags on the sheet and the clamp frame): offset.json + overlay",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<RegisterArgs>();
      cmd.add_option("IMAGE", a->image, "camera image of the clamped sheet (PNG, JPEG), at camera.json's resolution")->required();
      cmd.add_option("--camera", a->camera, "camera.json from `thermoform camera-calibrate`")->required();
      cmd.add_option("--frame", a->frame, "frame.json: the clamp frame's tags (`thermoform frame-template`, surveyed)")->required();
      cmd.add_option("--sheet", a->sheet, "registration.json of the print on the sheet (from prepare/invert)")->required();
      cmd.add_option("--out", a->out, "offset.json to write")->required();
      cmd.add_option("--overlay", a->overlay, "overlay PNG (default: OUT with -overlay.png)");
      cmd.add_option("--tolerance-mm", a->tolerance_mm,
                     "exit 4 when a sheet tag lies further than this from its place (0: no check)");
      cmd.add_flag("--ignore-tag-heights", a->ignore_heights,
                   "treat the frame tags as lying in the sheet plane (to see what their height is worth; not for use)");
      return [a]() {
        const auto camera = tf::vision::load_camera(a->camera);
        const auto frame = tf::vision::load_tag_layout(a->frame);
        const auto sheet = tf::vision::load_tag_layout(a->sheet);
        const auto image = tf::vision::load_camera_image(a->image);
        tf::vision::RegistrationOptions o;
        o.use_tag_heights = !a->ignore_heights;
        const tf::vision::SheetRegistrar registrar(camera, frame, sheet, o);
        const auto r = registrar.register_image(image);
        {
          std::ofstream out(a->out);
          out << tf::vision::offset_json(r);
          if (!out) throw tf::sim::Error(a->out + ": cannot write");
        }
        std::string overlay = a->overlay;
        if (overlay.empty()) {
          std::filesystem::path p(a->out);
          overlay = (p.parent_path() / (p.stem().string() + "-overlay.png")).string();
        }
        tf::vision::save_camera_image(tf::vision::draw_registration_overlay(image, camera, sheet, r), overlay);
        for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
        if (!r.ok) {
          std::cerr << "thermoform: not registered: " << r.error << "\n";
          return 3;
        }
        char buf[256];
        std::snprintf(buf, sizeof buf, "register: dx %+.3f mm, dy %+.3f mm, rotation %+.3f deg (1 sigma %.3f mm, %.3f deg), %zu sheet and %zu frame tags",
                      r.dx_mm, r.dy_mm, r.rotation_deg, std::hypot(r.sigma_dx_mm, r.sigma_dy_mm), r.sigma_rotation_deg,
                      r.sheet_tags_used.size(), r.frame_tags_used.size());
        std::cout << buf << "\n" << r.correction_text() << "\nwrote " << a->out << " and " << overlay << "\n";
        if (a->tolerance_mm > 0 && r.max_displacement_mm > a->tolerance_mm) {
          std::cerr << "thermoform: the sheet is off by up to " << r.max_displacement_mm << " mm, more than --tolerance-mm "
                    << a->tolerance_mm << "\n";
          return 4;
        }
        return 0;
      };
    }};

}  // namespace
