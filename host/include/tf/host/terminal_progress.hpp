#pragma once
// A progress bar on stderr for long work. On a terminal it redraws one line in place; when
// stderr is a pipe or file (CI, the daemon's logs) it prints a line per 10 % instead, so logs
// stay readable. Its operator() is a tf::sim::ProgressFn.
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>

#include "tf/sim/progress.hpp"

namespace tf::host {

class TerminalProgress {
 public:
  explicit TerminalProgress(std::FILE* out = stderr);
  ~TerminalProgress();  // ends the line it drew
  void operator()(std::string_view stage, double fraction, std::string_view detail);
  void finish();
  sim::ProgressFn fn() { return [this](auto s, double f, auto d) { (*this)(s, f, d); }; }
  // The bar as text, for tests: "[#####     ]  50% stage detail".
  static std::string render(std::string_view stage, double fraction, std::string_view detail, int width);

 private:
  std::FILE* out_;
  bool tty_;
  bool open_line_ = false;
  std::string stage_;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace tf::host
