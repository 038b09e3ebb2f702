#include "tf/host/terminal_progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace tf::host {

TerminalProgress::TerminalProgress(std::FILE* out) : out_(out), tty_(isatty(fileno(out)) != 0) {}

TerminalProgress::~TerminalProgress() { finish(); }

std::string TerminalProgress::render(std::string_view stage, double fraction, std::string_view detail,
                                     int width) {
  if (!std::isfinite(fraction)) fraction = 0.0;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int filled = static_cast<int>(std::lround(fraction * width));
  std::string line = "[";
  line.append(static_cast<size_t>(filled), '#');
  line.append(static_cast<size_t>(width - filled), ' ');
  char pct[16];
  std::snprintf(pct, sizeof pct, "] %3d%% ", static_cast<int>(std::floor(fraction * 100.0 + 1e-9)));
  line += pct;
  line += stage;
  if (!detail.empty()) {
    line += "  ";
    line += detail;
  }
  return line;
}

void TerminalProgress::operator()(std::string_view stage, double fraction, std::string_view detail) {
  const bool new_stage = stage != stage_;
  if (new_stage) {
    if (open_line_) std::fputc('\n', out_);
    open_line_ = false;
    stage_ = stage;
    last_decile_ = -1;
  }
  if (tty_) {
    // Redraw at most every 50 ms, except at the end of a stage.
    const auto now = std::chrono::steady_clock::now();
    if (!new_stage && fraction < 1.0 && now - last_draw_ < std::chrono::milliseconds(50)) return;
    last_draw_ = now;
    std::string line = render(stage, fraction, detail, 30);
    std::fprintf(out_, "\r%s\033[K", line.c_str());
    open_line_ = true;
  } else {
    const int decile = static_cast<int>(std::floor(std::clamp(fraction, 0.0, 1.0) * 10.0));
    if (decile == last_decile_) return;
    last_decile_ = decile;
    std::fprintf(out_, "%s\n", render(stage, fraction, detail, 20).c_str());
  }
  std::fflush(out_);
}

void TerminalProgress::finish() {
  if (open_line_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  open_line_ = false;
}

}  // namespace tf::host
