// `thermoform inspect` and `thermoform example-mold` as a user runs them: exit codes, the
// one-line errors, the printed summary and the JSON report, on files the test writes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.hpp"

namespace fs = std::filesystem;
using tf::host::test::CliRun;
using tf::host::test::thermoform;
using tf::host::test::write;

namespace {

fs::path temp_dir() { return tf::host::test::temp_dir("tf_inspect"); }

const std::string kTet = "v 0 0 0\nv 40 0 0\nv 0 40 0\nv 0 0 40\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n";

}  // namespace

TEST(CmdInspect, CleanModelExitsZeroAndPrintsSize) {
  const auto dir = temp_dir();
  const auto p = write(dir / "tet.obj", kTet);
  const CliRun r = thermoform("inspect " + p + " --json " + (dir / "r.json").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("vertices: 4, faces: 4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("size as loaded: 40 x 40 x 40 mm"), std::string::npos) << r.output;
  const auto j = nlohmann::json::parse(std::ifstream(dir / "r.json"));
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_EQ(j["faces"].get<int>(), 4);
  EXPECT_DOUBLE_EQ(j["size_mm"][2].get<double>(), 40.0);
  EXPECT_TRUE(j["sheet_fit"]["fits"].get<bool>());
}

TEST(CmdInspect, NanModelExitsNonZeroNamingTheDefect) {
  const auto dir = temp_dir();
  const auto p = write(dir / "nan.obj", "v 0 0 0\nv 40 0 0\nv nan 40 0\nv 0 0 40\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  const CliRun r = thermoform("inspect " + p + " --out-stl " + (dir / "o.stl").string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("error: " + p + ": 1 vertex and 0 UVs are NaN"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "o.stl"));  // nothing written from a broken model
}

TEST(CmdInspect, WarningsExitZero) {
  const auto dir = temp_dir();
  write(dir / "m.mtl", "newmtl paint\nmap_Kd gone.png\n");
  const auto p = write(dir / "m.obj", "mtllib m.mtl\nusemtl paint\n" + kTet);
  const CliRun r = thermoform("inspect " + p);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: " + p + ": 1 material has a texture that cannot be loaded"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(NOT loaded)"), std::string::npos) << r.output;
}

TEST(CmdInspect, UnreadableFilesGiveOneErrorLine) {
  const auto dir = temp_dir();
  const CliRun missing = thermoform("inspect " + (dir / "none.obj").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("thermoform: error: " + (dir / "none.obj").string() + ": model file not found"),
            std::string::npos)
      << missing.output;
  const CliRun empty = thermoform("inspect " + write(dir / "e.stl", ""));
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.output.find("is empty"), std::string::npos) << empty.output;
  const CliRun oor = thermoform("inspect " + write(dir / "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"));
  EXPECT_EQ(oor.exit_code, 1);
  EXPECT_NE(oor.output.find("1 face references a missing vertex (e.g. vertex 4"), std::string::npos) << oor.output;
}

TEST(CmdInspect, TooLargeModelSuggestsAFitThatWorks) {
  const auto dir = temp_dir();
  const auto p = write(dir / "big.obj", "v 0 0 0\nv 400 0 0\nv 0 100 0\nv 0 0 40\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n");
  const CliRun r = thermoform("inspect " + p);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("180 mm too wide (x)"), std::string::npos) << r.output;  // 400 - 220
  EXPECT_NE(r.output.find("--fit-mm 220 or less would fit"), std::string::npos) << r.output;
  const CliRun fitted = thermoform("inspect " + p + " --fit-mm 220 --out-stl " + (dir / "p.stl").string());
  EXPECT_NE(fitted.output.find("the placed model fits"), std::string::npos) << fitted.output;
  EXPECT_NE(fitted.output.find("220 x 55 x 22 mm"), std::string::npos) << fitted.output;
  EXPECT_EQ(fs::file_size(dir / "p.stl"), 84u + 4u * 50u);
}

TEST(CmdInspect, ExampleMoldWritesAClosedMold) {
  const auto dir = temp_dir();
  const CliRun w = thermoform("example-mold hemisphere --radius-mm 30 --segments 12 --rings 3 --out " + (dir / "h.stl").string());
  EXPECT_EQ(w.exit_code, 0) << w.output;
  EXPECT_NE(w.output.find("38 vertices, 72 faces, 60 x 60 x 30 mm"), std::string::npos) << w.output;
  const CliRun r = thermoform("inspect " + (dir / "h.stl").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("boundary"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("non-manifold"), std::string::npos) << r.output;
  EXPECT_NE(thermoform("example-mold cone --out x.stl").exit_code, 0);
  EXPECT_NE(thermoform("example-mold pyramid --base-mm -3 --out x.stl").exit_code, 0);
}

TEST(CmdInspect, HelpWorks) {
  const CliRun r = thermoform("inspect --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--fit-mm"), std::string::npos);
}

TEST(CmdInspect, SheetFromParamsFile) {
  const auto dir = temp_dir();
  const auto p = write(dir / "tet.obj", kTet);  // 40 x 40 x 40 mm
  const auto params = write(dir / "P.json", R"({"sheet_width_mm": 50, "clamp_overlap_mm": 10})");  // 30 mm usable
  const CliRun r = thermoform("inspect " + p + " --params " + params);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("10 mm too wide (x)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--fit-mm 30 or less would fit"), std::string::npos) << r.output;
  const auto bad = write(dir / "B.json", R"({"sheet_widht_mm": 50})");
  const CliRun b = thermoform("inspect " + p + " --params " + bad);
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_NE(b.output.find("unknown field 'sheet_widht_mm'"), std::string::npos) << b.output;
}

TEST(CmdInspect, SaysWhatKindOfSurfaceTheModelIsAndHowItWillBeClosed) {
  const auto dir = temp_dir();
  struct Case {
    std::string make, kind, text;
  };
  for (const Case& c : {Case{"relief --base-mm 100 --height-mm 10 --segments 20", "rim", "open surface with one rim"},
                        Case{"scan-with-holes --radius-mm 30 --holes 100 --segments 96 --rings 32", "holes",
                             "solid with small holes, 100 boundary loops (800 border edges)"},
                        Case{"hemisphere", "closed", "surface: closed solid"}}) {
    const std::string stl = (dir / "m.stl").string(), json = (dir / "m.json").string();
    ASSERT_EQ(thermoform("example-mold " + c.make + " --out " + stl).exit_code, 0) << c.make;
    const CliRun r = thermoform("inspect " + stl + " --json " + json);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(c.text), std::string::npos) << r.output;
    const auto j = nlohmann::json::parse(std::ifstream(json));
    EXPECT_EQ(j["surface"]["kind"].get<std::string>(), c.kind) << c.make;
  }
}
