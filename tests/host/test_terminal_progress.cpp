// The terminal progress bar: its rendering, and the per-10 % lines it writes to a non-terminal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "tf/host/terminal_progress.hpp"

using tf::host::TerminalProgress;

TEST(TerminalProgress, RenderHalfAndEnds) {
  EXPECT_EQ(TerminalProgress::render("forming", 0.5, "t = 1.2 s", 10), "[#####     ]  50% forming  t = 1.2 s");
  EXPECT_EQ(TerminalProgress::render("x", 0.0, "", 4), "[    ]   0% x");
  EXPECT_EQ(TerminalProgress::render("x", 1.0, "", 4), "[####] 100% x");
}

TEST(TerminalProgress, RenderClampsAndSurvivesNan) {
  EXPECT_EQ(TerminalProgress::render("s", 1.7, "", 4), "[####] 100% s");
  EXPECT_EQ(TerminalProgress::render("s", -0.3, "", 4), "[    ]   0% s");
  EXPECT_EQ(TerminalProgress::render("s", std::nan(""), "", 4), "[    ]   0% s");
  EXPECT_EQ(TerminalProgress::render("s", 0.999, "", 10), "[##########]  99% s");  // never shows 100 % early
}

TEST(TerminalProgress, PipeGetsOneLinePerDecile) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    TerminalProgress bar(f);
    for (int i = 0; i <= 100; ++i) bar("stage", i / 100.0, "");
    bar("next", 0.0, "");
  }
  std::rewind(f);
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f)) text += buf;
  std::fclose(f);
  int lines = 0;
  for (char c : text) lines += c == '\n';
  EXPECT_EQ(lines, 12) << text;  // 0 %, 10 %, ..., 100 % of "stage", then "next" at 0 %
  EXPECT_NE(text.find("100% stage"), std::string::npos) << text;
  EXPECT_NE(text.find("0% next"), std::string::npos) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos);  // no in-place redraws into a file
}

TEST(TerminalProgress, FnForwardsToTheBar) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    TerminalProgress bar(f);
    tf::sim::ProgressFn fn = bar.fn();
    tf::sim::report(fn, "mold", 0.3, "booleans");
  }
  std::rewind(f);
  char buf[256] = {};
  ASSERT_NE(std::fgets(buf, sizeof buf, f), nullptr);
  std::fclose(f);
  EXPECT_NE(std::string(buf).find("30% mold  booleans"), std::string::npos) << buf;
}
