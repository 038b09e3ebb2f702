// `thermoform pattern`, `flow` and `measure` as a user runs them: files written, sizes, and
// bad input answered with one clear line and a non-zero exit.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/vision/optical_flow.hpp"

namespace fs = std::filesystem;
using tf::host::test::temp_dir;
using tf::host::test::thermoform;

TEST(CmdCalibration, PatternWritesImageAndLayout) {
  const fs::path d = temp_dir("cmd_cal");
  const auto r = thermoform("pattern --out " + (d / "pattern.png").string() + " --dpi 50 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const tf::sim::Image im = tf::sim::load_image((d / "pattern.png").string());
  EXPECT_EQ(im.width, static_cast<int>(std::lround(240 / 25.4 * 50)));  // the default sheet
  std::ifstream in(d / "pattern.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["tags"].size(), 4u);
  EXPECT_EQ(j["checker"]["patches"].size(), 24u);
  EXPECT_NE(r.output.find("the mold must stand inside"), std::string::npos) << r.output;
}

TEST(CmdCalibration, FlowOfAnImageWithItselfIsZero) {
  const fs::path d = temp_dir("cmd_cal");
  ASSERT_EQ(thermoform("pattern --out " + (d / "p.png").string() + " --dpi 40").exit_code, 0);
  const auto r = thermoform("flow " + (d / "p.png").string() + " " + (d / "p.png").string() + " --method dis --out " +
                            (d / "f.flo").string() + " --png " + (d / "f.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const tf::vision::FlowField f = tf::vision::read_flo((d / "f.flo").string());
  double worst = 0;
  for (float v : f.uv) worst = std::max(worst, double(std::abs(v)));
  EXPECT_LT(worst, 0.05);
  EXPECT_TRUE(fs::exists(d / "f.png"));
  const auto bad = thermoform("flow " + (d / "p.png").string() + " " + (d / "p.png").string() + " --method farneback --out x.flo");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("unknown method \"farneback\""), std::string::npos) << bad.output;
}

TEST(CmdCalibration, MeasureRefusesAScanWithoutTexture) {
  const fs::path d = temp_dir("cmd_cal");
  ASSERT_EQ(thermoform("pattern --out " + (d / "p.png").string() + " --dpi 40").exit_code, 0);
  std::ofstream(d / "bare.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const auto r = thermoform("measure --scan " + (d / "bare.obj").string() + " --pattern " + (d / "p.png").string() + " --out " +
                            (d / "m.json").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("the scan has no texture"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "m.json"));
}
