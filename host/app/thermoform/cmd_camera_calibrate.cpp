// thermoform camera-calibrate: camera.json from pictures of an AprilTag grid board, refused
// when it cannot be trusted (docs/registration.md). With --print-board it also writes the
// board (BOARD.json, made when missing) as a 1:1 PDF to print.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "tf/host/command.hpp"
#include "tf/sim/error.hpp"
#include "tf/vision/camera_calibration.hpp"
#include "tf/vision/tag_sheets.hpp"

namespace {

struct CalibArgs {
  std::vector<std::string> images;
  std::string board, out, print_board;
  int cols = 6, rows = 8, min_views = 6;
  double tag_size_mm = 20, spacing_mm = 26, max_error_px = 1.0, dpi = 600;
};

tf::host::CommandRegistrar reg{
    "camera-calibrate", "Camera intrinsics (camera.json) from images of an AprilTag grid board; --print-board writes the board",
    [](CLI::App& cmd) -> tf::host::CommandRun {
      auto a = std::make_shared<CalibArgs>();
      cmd.add_option("IMAGES", a->images, "pictures of the board from different angles (at least 6, the camera's working resolution)");
      cmd.add_option("--board", a->board, "BOARD.json: the board's tags (made with --print-board when it does not exist)")->required();
      cmd.add_option("--out", a->out, "camera.json to write");
      cmd.add_option("--print-board", a->print_board, "write the board as a 1:1 PDF (A4) to print at 100 %");
      cmd.add_option("--cols", a->cols, "new board: tags across (default 6)");
      cmd.add_option("--rows", a->rows, "new board: tags down (default 8)");
      cmd.add_option("--tag-size-mm", a->tag_size_mm, "new board: black square edge, mm (default 20)");
      cmd.add_option("--spacing-mm", a->spacing_mm, "new board: centre-to-centre spacing, mm (default 26)");
      cmd.add_option("--max-error-px", a->max_error_px, "refuse a calibration whose reprojection error (rms) is above this (default 1.0)");
      cmd.add_option("--min-views", a->min_views, "refuse with fewer usable views (default 6)");
      return [a]() {
        tf::vision::TagLayout board;
        if (std::filesystem::exists(a->board)) {
          board = tf::vision::load_tag_layout(a->board);
        } else if (!a->print_board.empty()) {
          tf::vision::BoardOptions bo;
          bo.cols = a->cols, bo.rows = a->rows, bo.tag_size_mm = a->tag_size_mm, bo.spacing_mm = a->spacing_mm;
          board = tf::vision::layout_calibration_board(bo);
          std::ofstream(a->board) << tf::vision::tag_layout_json(board);
          board.source = a->board;
          std::cout << "camera-calibrate: wrote the board layout " << a->board << "\n";
        } else {
          throw tf::sim::Error(a->board + ": no such board file; make one with --print-board board.pdf");
        }
        if (!a->print_board.empty()) {
          const auto page = tf::vision::draw_tag_page(board, tf::vision::kA4WidthMm, tf::vision::kA4HeightMm, a->dpi, true);
          tf::vision::write_tag_page(page, a->dpi, tf::vision::kA4WidthMm, tf::vision::kA4HeightMm, "", a->print_board);
          std::cout << "camera-calibrate: wrote " << a->print_board
                    << " (A4, print at 100 %, glue flat on a rigid board, check one tag with a ruler)\n";
          if (a->images.empty()) return 0;
        }
        if (a->images.empty()) throw tf::sim::Error("no IMAGES given: pass the pictures of the board");
        if (a->out.empty()) throw tf::sim::Error("--out camera.json is needed to calibrate");
        std::vector<tf::sim::Image> ims;
        for (const auto& p : a->images) {
          ims.push_back(tf::vision::load_camera_image(p));
          std::cerr << "\rcamera-calibrate: read " << ims.size() << " / " << a->images.size() << std::flush;
        }
        std::cerr << "\n";
        tf::vision::CalibrationOptions o;
        o.max_rms_px = a->max_error_px;
        o.min_views = a->min_views;
        const auto r = tf::vision::calibrate_camera(ims, a->images, board, o);
        for (const auto& v : r.views)
          if (v.used)
            std::printf("  %s: %d tags, %.3f px, board tilted %.1f deg\n", v.name.c_str(), v.tags, v.rms_px, v.tilt_deg);
        for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
        if (!r.ok) throw tf::sim::Error("calibration refused: " + r.error);
        std::ofstream out(a->out);
        out << tf::vision::camera_json(r.camera);
        if (!out) throw tf::sim::Error(a->out + ": cannot write");
        std::printf("camera-calibrate: %d x %d, fx %.1f fy %.1f px, reprojection error %.3f px over %d views (angles %.0f deg apart); wrote %s\n",
                    r.camera.width, r.camera.height, r.camera.camera_matrix(0, 0), r.camera.camera_matrix(1, 1), r.rms_px,
                    r.camera.views, r.angle_spread_deg, a->out.c_str());
        return 0;
      };
    }};

}  // namespace
