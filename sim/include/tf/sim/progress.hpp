#pragma once
// Progress of long work (simulation, inversion, mold booleans, grid search). The library
// reports; the caller decides how to show it: a terminal bar in the CLI
// (tf::host::TerminalProgress), a job's progress field in the daemon's API.
#include <functional>
#include <string_view>

namespace tf::sim {

// fraction in [0, 1] of the named stage; detail is a short human text ("t = 1.24 s").
using ProgressFn = std::function<void(std::string_view stage, double fraction, std::string_view detail)>;

inline void report(const ProgressFn& fn, std::string_view stage, double fraction,
                   std::string_view detail = {}) {
  if (fn) fn(stage, fraction, detail);
}

}  // namespace tf::sim
