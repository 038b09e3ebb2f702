// The print files as a user gets them, from a flat textured plate under a flat sheet (so the
// expected print is the plate's texture at physical scale): print.png carries its DPI, the
// AprilTag detector finds every registration.json tag in print.png within one pixel, the
// mirrored PNG is the exact left-right mirror, the PDF page is the sheet size in points; and
// `prepare` refuses a model larger than the forming area and a texture that fails to load.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <nlohmann/json.hpp>

#include "tf/host/prepare.hpp"
#include "tf/host/prepare_print.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/print/print_output.hpp"
#include "tf/sim/print/render.hpp"

using namespace tf;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tf_prepare_print_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// 80 x 60 mm plate, 2 mm high, a 4 x 3 texel texture of distinct colours.
sim::Mesh plate() {
  sim::Mesh m;
  m.V.resize(4, 3);
  m.V << -0.04, -0.03, 0.002, 0.04, -0.03, 0.002, 0.04, 0.03, 0.002, -0.04, 0.03, 0.002;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  m.UV.resize(4, 2);
  m.UV << 0, 0, 1, 0, 1, 1, 0, 1;
  m.FUV = m.F;
  sim::Image t;
  t.width = 4;
  t.height = 3;
  for (int i = 0; i < 12; ++i) {
    t.rgb.push_back(static_cast<std::uint8_t>(20 * i));
    t.rgb.push_back(static_cast<std::uint8_t>(255 - 20 * i));
    t.rgb.push_back(static_cast<std::uint8_t>((i % 2) * 200));
  }
  m.textures = {t};
  sim::Material mat;
  mat.name = "plate";
  mat.texture = 0;
  mat.texture_path = "plate.png";
  m.materials = {mat};
  m.face_material = Eigen::VectorXi::Zero(2);
  m.source_path = "plate.obj";
  return m;
}

sim::SheetCorrespondence flat_sheet(const sim::Params& p, double z_mm) {
  sim::SheetCorrespondence s;
  const int n = 24;
  s.flat_mm.resize((n + 1) * (n + 1), 2);
  s.formed_m.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -p.sheet_width_mm / 2 + p.sheet_width_mm * i / n, y = -p.sheet_length_mm / 2 + p.sheet_length_mm * j / n;
      s.flat_mm.row(j * (n + 1) + i) << x, y;
      s.formed_m.row(j * (n + 1) + i) << 1e-3 * x, 1e-3 * y, 1e-3 * z_mm;
    }
  s.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      s.F.row(f++) << a, a + 1, a + n + 2;
      s.F.row(f++) << a, a + n + 2, a + n + 1;
    }
  return s;
}

host::PrintFiles files(const std::string& png, const std::string& pdf, const std::string& registration) {
  host::PrintFiles f;
  f.png = png;
  f.pdf = pdf;
  f.registration = registration;
  return f;
}

std::map<int, Eigen::Vector2d> detect(const sim::Image& im) {
  image_u8_t* g = image_u8_create(im.width, im.height);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const std::uint8_t* p = &im.rgb[(static_cast<size_t>(y) * im.width + x) * 3];
      g->buf[y * g->stride + x] = static_cast<std::uint8_t>((p[0] + p[1] + p[2]) / 3);
    }
  apriltag_family_t* tf = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family(td, tf);
  td->quad_decimate = 1.0;
  td->nthreads = 2;
  zarray_t* dets = apriltag_detector_detect(td, g);
  std::map<int, Eigen::Vector2d> found;
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d;
    zarray_get(dets, i, &d);
    found[d->id] = Eigen::Vector2d(d->c[0], d->c[1]);
  }
  apriltag_detections_destroy(dets);
  apriltag_detector_destroy(td);
  tag36h11_destroy(tf);
  image_u8_destroy(g);
  return found;
}

}  // namespace

TEST(PreparePrint, FilesCarryScaleTagsAndMirror) {
  const fs::path d = temp_dir("files");
  const sim::Params params;
  host::PrintLayoutOptions o;
  EXPECT_TRUE(o.mirrored()) << "the paper's transfer-paper process is the default";
  o.dpi = 150;
  o.process = host::TransferProcess::kDirect;
  const sim::Mesh m = plate();
  const auto laid = host::lay_out_print(flat_sheet(params, 2.5), m, params, o);
  host::write_print_files(laid, params, o,
                          files((d / "print.png").string(), (d / "print.pdf").string(), (d / "registration.json").string()));
  o.process = host::TransferProcess::kTransferPaper;
  host::write_print_files(laid, params, o, files((d / "mirrored.png").string(), "", (d / "registration-m.json").string()));

  // DPI and sRGB in the file.
  // pHYs holds whole pixels per metre: within 0.5 px/m = 0.0127 dpi.
  EXPECT_NEAR(sim::read_png_dpi((d / "print.png").string()), 150, 0.013);
  EXPECT_TRUE(sim::read_png_is_srgb((d / "print.png").string()));
  const sim::Image png = sim::load_image((d / "print.png").string());
  const sim::PrintGeometry& g = laid.print.geometry;
  ASSERT_EQ(png.width, g.width_px);
  ASSERT_EQ(png.height, g.height_px);

  // The plate's texture at physical scale, the +y edge on top: texel (col 0, row 0) of the
  // texture is the plate's (-x, +y) corner, at flat (-40 + 10, 30 - 10) mm for its centre.
  auto png_at = [&](const sim::Image& im, const Eigen::Vector2d& mm) {
    const Eigen::Vector2d p = g.pixel_of_mm(mm);
    return &im.rgb[(static_cast<size_t>(std::floor(p.y())) * im.width + static_cast<size_t>(std::floor(p.x()))) * 3];
  };
  for (int ty = 0; ty < 3; ++ty)
    for (int tx = 0; tx < 4; ++tx) {
      const Eigen::Vector2d centre(-40 + 10 + 20 * tx, 30 - 10 - 20 * ty);
      const std::uint8_t* p = png_at(png, centre);
      const int i = ty * 4 + tx;
      EXPECT_EQ(p[0], 20 * i) << "texel " << tx << "," << ty;
      EXPECT_EQ(p[1], 255 - 20 * i);
    }

  // The transfer-paper PNG is the exact mirror of the direct one; registration.json says
  // which one was written.
  const sim::Image mir = sim::load_image((d / "mirrored.png").string());
  sim::Image unmirrored = mir;
  sim::mirror_horizontally(unmirrored);
  EXPECT_EQ(unmirrored.rgb, png.rgb);
  EXPECT_NE(mir.rgb, png.rgb);
  EXPECT_NE(slurp(d / "registration-m.json").find("\"mirrored_print\": true"), std::string::npos);
  EXPECT_NE(slurp(d / "registration.json").find("\"mirrored_print\": false"), std::string::npos);

  // Tags: detected in print.png where registration.json says, within one pixel.
  const auto tags = vision::parse_registration_json(slurp(d / "registration.json"), "registration.json");
  ASSERT_GE(tags.size(), 8u);
  const auto found = detect(png);
  for (const auto& t : tags) {
    ASSERT_TRUE(found.count(t.id)) << "tag " << t.id;
    EXPECT_LT((found.at(t.id) - g.pixel_of_mm(t.center_mm)).norm(), 1.0) << "tag " << t.id;
  }
  EXPECT_EQ(found.size(), tags.size());

  // The PDF page is the sheet and its margins, in points.
  const std::string pdf = slurp(d / "print.pdf");
  std::smatch mm;
  ASSERT_TRUE(std::regex_search(pdf, mm, std::regex(R"(/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+)\s*\])")));
  const double margin = sim::PrintPdfLayout{}.margin_mm;
  EXPECT_NEAR(std::stod(mm[1]), (params.sheet_width_mm + 2 * margin) / 25.4 * 72, 0.01);
  EXPECT_NEAR(std::stod(mm[2]), (params.sheet_length_mm + 2 * margin) / 25.4 * 72, 0.01);
  fs::remove_all(d);
}

TEST(PreparePrint, PreviewShowsThePrintOnTheFormedSheet) {
  const sim::Params params;
  host::PrintLayoutOptions o;
  o.dpi = 50;
  o.tags = false;
  o.marks = false;
  o.background_rgb = {0, 0, 1};
  const auto sheet = flat_sheet(params, 2.5);
  const auto laid = host::lay_out_print(sheet, plate(), params, o);
  const sim::Image pv = host::render_preview(sheet, laid.print, 300, 200);
  // The sheet fills the middle of the view: blue background print there, the plate's colours
  // (red-green texels, never pure blue) at the centre.
  const std::uint8_t* c = &pv.rgb[(100 * 300 + 150) * 3];
  EXPECT_GT(c[0] + c[1], c[2]) << "centre shows the plate";
  const std::uint8_t* e = &pv.rgb[(100 * 300 + 105) * 3];  // ~88 mm left of the centre: sheet, no plate
  EXPECT_GT(e[2], e[0] + 30) << "beside the plate the blue print background";
}

TEST(PreparePrint, ClearWindowIsSeeThroughInThePreview) {
  const sim::Params params;
  host::PrintLayoutOptions o;
  o.dpi = 50;
  o.tags = false;
  o.marks = false;
  o.clear_materials = {"plate"};
  const auto sheet = flat_sheet(params, 2.5);
  const auto laid = host::lay_out_print(sheet, plate(), params, o);
  // The whole 80 x 60 mm plate is a clear window, left unprinted.
  EXPECT_NEAR(laid.print.report.clear_print_area_mm2, 80 * 60, 0.01 * 80 * 60);
  const nlohmann::json j = host::print_report_json(laid, params, o);
  EXPECT_NEAR(j["clear_print_area_mm2"].get<double>(), 80 * 60, 0.01 * 80 * 60);
  // In the preview the window shows the checkerboard behind the sheet: two grey levels within
  // a few checker squares at the centre, where the unprinted sheet would otherwise be one
  // shaded white.
  const int w = 300, h = 200;
  const sim::Image pv = host::render_preview(sheet, laid.print, w, h);
  int lo = 255, hi = 0;
  for (int y = 90; y < 110; ++y)
    for (int x = 130; x < 170; ++x) {
      const int v = pv.rgb[(static_cast<size_t>(y) * w + x) * 3];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  EXPECT_GT(hi - lo, 40) << "no checkerboard seen through the window";
  o.clear_materials.clear();
  const auto opaque = host::lay_out_print(sheet, plate(), params, o);
  const sim::Image pv2 = host::render_preview(sheet, opaque.print, w, h);
  EXPECT_NE(pv2.rgb, pv.rgb);
}

TEST(PreparePrint, TrimLineIsPrintedWhereTheSheetLeavesThePlate) {
  // A flat sheet on the plate (z = 0.5 mm) with a raised square 40 x 40 mm at 10 mm: the trim
  // line at 1 mm runs on the square's boundary ramp, printed black on the sheet.
  sim::Params params;
  sim::SheetCorrespondence s = flat_sheet(params, 0.5);
  for (Eigen::Index i = 0; i < s.flat_mm.rows(); ++i) {
    const Eigen::Vector2d p = s.flat_mm.row(i);
    if (std::abs(p.x()) <= 30 && std::abs(p.y()) <= 30) s.formed_m(i, 2) = 10e-3;
  }
  sim::Mesh m = plate();
  m.V.col(2).setConstant(0.0);  // the plate (and so the base plate) at z = 0
  m.V.row(0).z() = 0.0;
  host::PrintLayoutOptions o;
  o.dpi = 100;
  o.tags = false;
  o.marks = false;
  o.background_rgb = {1, 1, 1};
  const auto laid = host::lay_out_print(s, m, params, o);
  ASSERT_EQ(laid.trim.loops.size(), 1u);
  EXPECT_DOUBLE_EQ(laid.trim_height_mm, params.sheet_thickness_mm);
  // Every loop point: formed z at the level, and the print black there.
  const sim::PrintGeometry& g = laid.print.geometry;
  for (const Eigen::Vector2d& q : laid.trim.loops[0].flat_mm) {
    const Eigen::Vector2d px = g.pixel_of_mm(q);
    const std::uint8_t* c = &laid.print.image.rgb[(static_cast<size_t>(px.y()) * g.width_px + static_cast<size_t>(px.x())) * 3];
    EXPECT_EQ(c[0] + c[1] + c[2], 0) << q.transpose();
  }
  for (const Eigen::Vector3d& q : laid.trim.loops[0].formed_m) EXPECT_NEAR(q.z(), 1e-3, 1e-12);
}

TEST(PreparePrint, ProcessAndMarginTextSayWhichWayAndWhichSide) {
  host::PrintLayoutOptions o;
  const sim::PrintGeometry g = sim::PrintGeometry::for_sheet(240, 260, 300);
  EXPECT_EQ(host::parse_process("transfer-paper", "--process"), host::TransferProcess::kTransferPaper);
  EXPECT_EQ(host::parse_process("direct", "--process"), host::TransferProcess::kDirect);
  try {
    host::parse_process("inkjet", "--process");
    FAIL();
  } catch (const sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--process 'inkjet'"), std::string::npos);
  }
  auto joined = [](const host::MarginText& t) {
    std::string s;
    for (const auto& l : t.top) s += l + "\n";
    for (const auto& l : t.bottom) s += l + "\n";
    return s;
  };
  const std::string paper = joined(host::print_margin_text(o, g));
  EXPECT_NE(paper.find("MIRRORED"), std::string::npos);
  EXPECT_NE(paper.find("FACE DOWN"), std::string::npos);
  EXPECT_NE(paper.find("240.0 x 260.0 mm"), std::string::npos);
  o.process = host::TransferProcess::kDirect;
  const std::string direct = joined(host::print_margin_text(o, g));
  EXPECT_NE(direct.find("NOT mirrored"), std::string::npos);
  EXPECT_EQ(direct.find("FACE DOWN"), std::string::npos);

  // The instruction sheet says the same, with the sheet size and where tag 0 is.
  const sim::Params params;
  host::PrintLayoutOptions po;
  po.dpi = 50;
  const auto laid = host::lay_out_print(flat_sheet(params, 2.5), plate(), params, po);
  std::string sheet;
  for (const auto& l : host::instruction_lines(laid, params, po, "plate.obj")) sheet += l + "\n";
  for (const char* key : {"plate.obj", "240.0 x 260.0 mm", "MIRRORED", "printed side DOWN", "100 %", "tag 0", "front LEFT"})
    EXPECT_NE(sheet.find(key), std::string::npos) << key << "\n" << sheet;
}

TEST(PreparePrint, ColoursParseOrNameTheFlag) {
  EXPECT_NEAR(host::parse_colour("#FF8000", "--background")(1), 128 / 255.0, 1e-12);
  EXPECT_NEAR(host::parse_colour("0,255,10", "--background")(2), 10 / 255.0, 1e-12);
  try {
    host::parse_colour("red", "--background");
    FAIL();
  } catch (const sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--background"), std::string::npos);
  }
  EXPECT_THROW(host::parse_colour("1,2", "--background"), sim::Error);
  EXPECT_THROW(host::parse_colour("1,2,300", "--background"), sim::Error);
}

namespace {
// A closed box OBJ (mm), optionally with a material naming a texture.
void write_box_obj(const fs::path& p, double sx, double sy, double sz, const std::string& texture) {
  std::ofstream f(p);
  if (!texture.empty()) {
    std::ofstream mtl(p.parent_path() / "box.mtl");
    mtl << "newmtl skin\nKd 1 1 1\nmap_Kd " << texture << "\n";
    f << "mtllib box.mtl\nusemtl skin\n";
  }
  for (int i = 0; i < 8; ++i) f << "v " << ((i & 1) ? sx / 2 : -sx / 2) << " " << ((i & 2) ? sy / 2 : -sy / 2) << " " << ((i & 4) ? sz : 0) << "\n";
  f << "vt 0 0\nvt 1 0\nvt 1 1\n";
  const int q[6][4] = {{1, 3, 4, 2}, {5, 6, 8, 7}, {1, 2, 6, 5}, {3, 7, 8, 4}, {1, 5, 7, 3}, {2, 4, 8, 6}};
  for (auto& s : q) {
    f << "f " << s[0] << "/1 " << s[1] << "/2 " << s[2] << "/3\n";
    f << "f " << s[0] << "/1 " << s[2] << "/2 " << s[3] << "/3\n";
  }
}
}  // namespace

TEST(Prepare, ModelLargerThanTheFormingAreaIsRefused) {
  const fs::path d = temp_dir("big");
  write_box_obj(d / "box.obj", 215, 100, 20, "");  // fits inside the clamp (220 mm) but not inside the tags
  host::PrepareOptions o;
  o.model_path = (d / "box.obj").string();
  o.out_dir = (d / "out").string();
  try {
    host::run_prepare(o);
    FAIL() << "no error";
  } catch (const sim::Error& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("forming area"), std::string::npos) << w;
    EXPECT_NE(w.find("--fit-mm"), std::string::npos) << w;
  }
  fs::remove_all(d);
}

TEST(Prepare, TextureThatFailsToLoadIsRefused) {
  const fs::path d = temp_dir("tex");
  write_box_obj(d / "box.obj", 50, 40, 20, "missing-skin.png");
  host::PrepareOptions o;
  o.model_path = (d / "box.obj").string();
  o.out_dir = (d / "out").string();
  try {
    host::run_prepare(o);
    FAIL() << "no error";
  } catch (const sim::Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing-skin.png"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(Prepare, EndToEndOnATexturedBoxWritesEveryFile) {
  const fs::path d = temp_dir("e2e");
  {
    // A 4 x 4 checker texture written through the project's PNG writer.
    sim::Image t;
    t.width = t.height = 4;
    for (int i = 0; i < 16; ++i)
      for (int k = 0; k < 3; ++k) t.rgb.push_back(((i / 4 + i % 4) % 2) ? 255 : 0);
    sim::write_png_with_dpi(t, 72, (d / "skin.png").string());
  }
  write_box_obj(d / "box.obj", 60, 40, 20, "skin.png");
  host::PrepareOptions o;
  o.model_path = (d / "box.obj").string();
  o.out_dir = (d / "out").string();
  o.triangles = 1500;
  o.print.dpi = 50;
  o.preview_width_px = 320;
  o.preview_height_px = 240;
  const host::PrepareResult r = host::run_prepare(o);
  for (const char* f : {"print.png", "print.pdf", "instructions.pdf", "mold-negative.stl", "mold-positive.stl",
                        "formed.obj", "preview.png", "thickness.png", "stretch.png", "trim.svg", "registration.json",
                        "report.json"})
    EXPECT_TRUE(fs::exists(d / "out" / f)) << f;
  EXPECT_NEAR(sim::read_png_dpi((d / "out" / "print.png").string()), 50, 0.013);
  EXPECT_TRUE(sim::read_png_is_srgb((d / "out" / "print.png").string()));
  const std::string rep = slurp(d / "out" / "report.json");
  for (const char* key : {"\"stages\"", "\"simulate\"", "\"print\"", "\"min_thickness_mm\"", "\"min_thickness_at_flat_mm\"",
                          "\"mirrored\": true", "\"process\": \"transfer-paper\"", "\"warnings\"", "\"clear_print_area_mm2\"",
                          "\"stretch_max_ratio\"", "\"trim_line\"", "\"loops\": 1"})
    EXPECT_NE(rep.find(key), std::string::npos) << key;
  const nlohmann::json j = nlohmann::json::parse(rep);
  // The box stretches the sheet: its walls and top are larger than the flat sheet they came from.
  EXPECT_GT(j["print"]["stretch_max_ratio"].get<double>(), 1.2);
  // The trim line runs around the 60 x 40 mm box: at least its perimeter on the part.
  EXPECT_GT(j["print"]["trim_line"]["formed_length_mm"].get<double>(), 2 * (60 + 40) * 0.95);
  // The sheet thins but stays positive, and the minimum lies on the sheet.
  EXPECT_GT(r.min_thickness_mm, 0.0);
  EXPECT_LT(r.min_thickness_mm, 1.0);
  EXPECT_LE(std::abs(r.min_thickness_flat_mm.x()), 120.0);
  EXPECT_EQ(r.stages.size(), 7u);
  fs::remove_all(d);
}
