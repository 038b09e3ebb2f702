#pragma once
// The print flags `thermoform invert` and `thermoform prepare` share (docs/print-image.md):
// the transfer process, clear windows, stretch compensation and the trim line.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "tf/host/prepare_print.hpp"
#include "tf/sim/error.hpp"

namespace tf::host {

struct PrintFlags {
  std::string process = "transfer-paper";
  std::vector<std::string> clear_materials;
  bool compensate_stretch = false;
  double max_compensated_ratio = 3.0;
  double trim_height_mm = 0;  // 0: the default (the sheet's thickness above the base plate)
  bool no_trim_line = false;
};

inline void add_print_flags(CLI::App& cmd, PrintFlags& f) {
  cmd.add_option("--process", f.process,
                 "transfer-paper (default, the paper's: laser-printed on thermal transfer paper and pressed face "
                 "down, so the PNG/PDF are mirrored) or direct (printed on the sheet itself, not mirrored)");
  cmd.add_option("--clear-material", f.clear_materials,
                 "leave the model's material NAME unprinted (a clear window on a transparent sheet); repeatable. "
                 "Texture alpha below one half is always left unprinted");
  cmd.add_flag("--compensate-stretch", f.compensate_stretch,
               "darken the print where forming stretches the sheet, so the toner's colour survives thinning "
               "(default: off; see docs/print-image.md)");
  cmd.add_option("--max-compensated-ratio", f.max_compensated_ratio,
                 "largest area ratio --compensate-stretch compensates (default 3)");
  cmd.add_option("--trim-height-mm", f.trim_height_mm,
                 "print the trim line this high above the base plate on the part (default: the sheet's thickness, "
                 "where the part meets the plate)");
  cmd.add_flag("--no-trim-line", f.no_trim_line, "leave the trim line out of the print");
}

inline void apply_print_flags(const PrintFlags& f, PrintLayoutOptions& o) {
  o.process = parse_process(f.process, "--process");
  o.clear_materials = f.clear_materials;
  o.compensate_stretch = f.compensate_stretch;
  if (!(f.max_compensated_ratio >= 1.0))
    throw sim::Error("--max-compensated-ratio " + std::to_string(f.max_compensated_ratio) + ": give a ratio >= 1");
  o.compensation.max_ratio = f.max_compensated_ratio;
  o.trim_line = !f.no_trim_line;
  if (f.trim_height_mm < 0)
    throw sim::Error("--trim-height-mm " + std::to_string(f.trim_height_mm) + ": give a height above the base plate in mm, > 0");
  if (f.trim_height_mm > 0) o.trim_height_mm = f.trim_height_mm;
}

}  // namespace tf::host
