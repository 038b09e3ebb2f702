// prepare.hpp: the pipeline, stage by stage, each timed into report.json.
#include "tf/host/prepare.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tf/host/prepare_placement.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/forming/forming.hpp"
#include "tf/sim/forming/forming_output.hpp"
#include "tf/sim/mesh/image_io.hpp"
#include "tf/sim/mesh/mesh_io.hpp"
#include "tf/sim/mesh/mesh_validate.hpp"
#include "tf/sim/mesh/placement.hpp"
#include "tf/sim/print/render.hpp"
#include "tf/sim/forming/thickness_map.hpp"

namespace tf::host {

namespace fs = std::filesystem;

namespace {

class Stopwatch {
 public:
  explicit Stopwatch(std::vector<StageTime>& out, std::string name) : out_(out), name_(std::move(name)) {}
  ~Stopwatch() {
    out_.push_back({name_, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count()});
  }

 private:
  std::vector<StageTime>& out_;
  std::string name_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// A material that names a texture which did not load is an error before anything is computed.
void check_textures(const sim::Mesh& m) {
  for (const sim::Material& mat : m.materials)
    if (!mat.texture_path.empty() && (mat.texture < 0 || m.textures.at(mat.texture).empty()))
      throw sim::Error(m.source_path + ": the texture '" + mat.texture_path + "' of material '" + mat.name +
                       "' failed to load" + (mat.texture_error.empty() ? "" : " (" + mat.texture_error + ")") +
                       ": put the image next to the model or fix the path in its material file");
}

}  // namespace

sim::Image render_preview(const sim::SheetCorrespondence& sheet, const sim::PrintImage& print, int w, int h) {
  sim::RenderMesh rm;
  rm.V = sheet.formed_m;
  rm.F = sheet.F;
  // Print UVs: u from the image's left edge, v from its bottom edge (v up = +y), pixel grid
  // centred on the sheet centre (PrintGeometry).
  const sim::PrintGeometry& g = print.geometry;
  const double iw = g.width_px * g.pixel_mm(), ih = g.height_px * g.pixel_mm();
  rm.UV.resize(sheet.flat_mm.rows(), 2);
  for (Eigen::Index i = 0; i < sheet.flat_mm.rows(); ++i)
    rm.UV.row(i) << (sheet.flat_mm(i, 0) + 0.5 * iw) / iw, (sheet.flat_mm(i, 1) + 0.5 * ih) / ih;
  rm.FUV = sheet.F;
  rm.face_texture = Eigen::VectorXi::Zero(sheet.F.rows());
  // Clear windows are see-through (alpha 0) over a checkerboard background.
  std::vector<std::uint8_t> alpha;
  if (std::find(print.clear.begin(), print.clear.end(), 1) != print.clear.end()) {
    alpha.resize(print.clear.size());
    for (size_t i = 0; i < print.clear.size(); ++i) alpha[i] = print.clear[i] ? 0 : 255;
  }
  rm.textures = {&print.image};
  rm.texture_alpha = {&alpha};
  sim::RenderOptions o;
  o.width = w;
  o.height = h;
  o.supersample = 2;
  o.background_rgb = {0.93, 0.93, 0.95};
  if (!alpha.empty()) o.checker_px = std::max(8, w / 60);
  o.light_dir = {-0.3, -0.6, 1.0};
  o.ambient = 0.35;
  // From the operator's side (-y), 40 degrees above the sheet.
  const Eigen::Vector3d view_dir(0, std::cos(40 * M_PI / 180), -std::sin(40 * M_PI / 180));
  // Frame the sheet, not stray vertices: a partial simulation can leave a few vertices far away.
  const double reach_m = 1e-3 * std::hypot(g.sheet_width_mm, g.sheet_length_mm);
  sim::Vertices near(sheet.formed_m.rows(), 3);
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < sheet.formed_m.rows(); ++i)
    if (sheet.formed_m.row(i).cwiseAbs().maxCoeff() <= reach_m) near.row(n++) = sheet.formed_m.row(i);
  near.conservativeResize(std::max<Eigen::Index>(n, 1), 3);
  if (n == 0) near.setZero();
  o.camera = sim::frame_bounds(sim::bounds(near), view_dir, {0, 0, 1}, true, double(w) / h, 30.0);
  return sim::render(rm, o).image;
}

PrepareResult run_prepare(const PrepareOptions& o, const sim::ProgressFn& progress) {
  PrepareResult res;
  const auto t_all = std::chrono::steady_clock::now();
  if (o.out_dir.empty()) throw sim::Error("prepare: --out DIR is required");
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw sim::Error(o.out_dir + ": cannot create the output folder (" + ec.message() + ")");
  auto out = [&](const std::string& name) { return (fs::path(o.out_dir) / name).string(); };
  auto wrote = [&](const std::string& p) { res.files.push_back(p); };

  const sim::Params params = o.params_path.empty() ? sim::Params{} : sim::load_params(o.params_path);
  nlohmann::json report;
  report["model"] = o.model_path;

  // 1. Load and check.
  sim::Mesh model;
  {
    Stopwatch sw(res.stages, "load");
    sim::report(progress, "load", 0.0, o.model_path);
    model = sim::load_model(o.model_path);
    for (const sim::Defect& d : sim::validate_mesh(model)) {
      if (d.severity == sim::Severity::kError) throw sim::Error(d.message);
      if (d.severity == sim::Severity::kWarning && d.kind != sim::DefectKind::kUnreadableTexture)
        res.warnings.push_back(d.message);
    }
    check_textures(model);
    report["model_faces"] = model.num_faces();
  }

  // 2. Placement and the forming-area check (the forming area is inside the tag band).
  sim::Placement pl;
  {
    Stopwatch sw(res.stages, "place");
    sim::PlacementOptions po;
    po.up = o.up;
    if (o.fit_mm) po.fit_m = *o.fit_mm * 1e-3;
    pl = sim::place_on_platform(model, po);
    const sim::SheetFit fit = sim::check_sheet_fit(pl.after, params);
    if (!fit.fits) throw sim::Error(o.model_path + ": " + fit.message);
    const vision::SheetRect fa =
        vision::forming_area(params.sheet_width_mm, params.sheet_length_mm, tag_options(params, o.print));
    const Eigen::Vector3d size_mm = pl.after.size() * 1e3;
    const double scale_x = fa.width() / size_mm.x(), scale_y = fa.height() / size_mm.y();
    if (o.print.tags && (size_mm.x() > fa.width() || size_mm.y() > fa.height())) {
      const double largest = std::max(size_mm.x(), size_mm.y()) * std::min(scale_x, scale_y);
      throw sim::Error(o.model_path + ": the placed model is " + std::to_string(size_mm.x()) + " x " +
                       std::to_string(size_mm.y()) + " mm but the forming area inside the registration tags is " +
                       std::to_string(fa.width()) + " x " + std::to_string(fa.height()) +
                       " mm: scale it with --fit-mm " + std::to_string(static_cast<int>(std::floor(largest))) +
                       " or use a larger sheet (sheet_width_mm / sheet_length_mm in --params)");
    }
    nlohmann::json rotation = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) rotation.push_back({pl.rotation(i, 0), pl.rotation(i, 1), pl.rotation(i, 2)});
    report["placement"] = {{"scale", pl.scale},
                           {"size_mm", {size_mm.x(), size_mm.y(), size_mm.z()}},
                           {"up_axis", o.up},
                           {"fit_mm", o.fit_mm ? nlohmann::json(*o.fit_mm) : nlohmann::json(nullptr)},
                           {"rotation", rotation},
                           {"translation_mm", {pl.translation.x() * 1e3, pl.translation.y() * 1e3, pl.translation.z() * 1e3}},
                           {"platform_from_model_file", "x_platform = scale * rotation * x_file + translation"}};
  }

  // 3. Molds (before the simulation: they are quick to fail). A model that cannot be molded
  // (open beyond repair, self-intersecting) still gets its print: the mold error is reported
  // in report.json and on the terminal, and the command exits 4.
  {
    Stopwatch sw(res.stages, "mold");
    try {
      const sim::MoldResult neg = sim::make_negative_mold(model, o.mold, progress);
      sim::write_stl(neg.mesh, out("mold-negative.stl"));
      wrote(out("mold-negative.stl"));
      const sim::MoldResult pos = sim::make_positive_mold(model, o.mold, progress);
      sim::write_stl(pos.mesh, out("mold-positive.stl"));
      wrote(out("mold-positive.stl"));
      for (const auto* m : {&neg, &pos}) {
        for (const auto& w : m->warnings) res.warnings.push_back(w);
        for (const auto& r : m->repairs) res.warnings.push_back("mold repair: " + r);
      }
      report["mold"] = {{"negative_volume_mm3", neg.volume_m3 * 1e9},
                        {"positive_volume_mm3", pos.volume_m3 * 1e9},
                        {"vent_holes", pos.vents.size()}};
    } catch (const sim::Error& e) {
      res.mold_error = e.what();
      res.warnings.push_back(std::string("no molds written: ") + e.what());
      report["mold"] = {{"error", e.what()}};
    }
  }

  // 4. Simulation.
  sim::FormingResult formed;
  sim::SimulationOptions so;
  so.target_triangles = o.triangles;
  so.max_wall_time_s = o.max_wall_time_s;
  {
    Stopwatch sw(res.stages, "simulate");
    formed = sim::simulate_forming(model, params, so, progress);
    res.simulation_completed = formed.completed;
    for (const auto& w : formed.warnings) res.warnings.push_back("simulation: " + w);
    if (!formed.completed)
      res.warnings.push_back("simulation stopped early (" + formed.termination + "): the print follows a partial result");
    // formed.obj overlays the MODEL file (prepare_placement.hpp): back through the placement.
    sim::FormingResult in_model_file = formed;
    in_model_file.formed = to_model_file(pl, formed.formed);
    sim::write_formed_obj(in_model_file, out("formed.obj"));
    wrote(out("formed.obj"));
    report["simulation"] = nlohmann::json::parse(sim::forming_report_json(formed, params, so, o.model_path));
  }
  const sim::SheetCorrespondence sheet = sim::correspondence_of(formed);

  // 5. The print.
  LaidOutPrint print;
  {
    Stopwatch sw(res.stages, "print");
    print = lay_out_print(sheet, model, params, o.print, progress);
    for (const auto& w : print.warnings) res.warnings.push_back(w);
    PrintFiles files{out("print.png"), out("print.pdf"), out("registration.json"), out("stretch.png"),
                     o.print.trim_line ? out("trim.svg") : "", out("instructions.pdf"),
                     fs::path(o.model_path).filename().string()};
    write_print_files(print, params, o.print, files);
    for (const std::string* f : {&files.png, &files.pdf, &files.registration, &files.stretch_png, &files.trim_svg,
                                 &files.instructions})
      if (!f->empty()) wrote(*f);
    report["print"] = print_report_json(print, params, o.print);
  }

  // 6. Pictures.
  {
    Stopwatch sw(res.stages, "preview");
    sim::report(progress, "preview", 0.0, "rendering");
    sim::write_png(render_preview(sheet, print.print, o.preview_width_px, o.preview_height_px), out("preview.png"));
    wrote(out("preview.png"));
  }
  {
    Stopwatch sw(res.stages, "thickness");
    sim::write_png(sim::render_thickness_map(formed), out("thickness.png"));
    wrote(out("thickness.png"));
  }

  // Thickness minimum and where it is (face centroid).
  if (formed.thickness_m.size() == formed.F.rows() && formed.F.rows() > 0) {
    Eigen::Index fmin = 0;
    res.min_thickness_mm = formed.thickness_m.minCoeff(&fmin) * 1e3;
    res.min_thickness_flat_mm = Eigen::Vector2d::Zero();
    res.min_thickness_formed_mm = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      res.min_thickness_flat_mm += sheet.flat_mm.row(formed.F(fmin, k)).transpose() / 3.0;
      res.min_thickness_formed_mm += sheet.formed_m.row(formed.F(fmin, k)).transpose() * (1e3 / 3.0);
    }
  }
  report["min_thickness_mm"] = res.min_thickness_mm;
  report["min_thickness_at_flat_mm"] = {res.min_thickness_flat_mm.x(), res.min_thickness_flat_mm.y()};
  report["min_thickness_at_formed_mm"] = {res.min_thickness_formed_mm.x(), res.min_thickness_formed_mm.y(),
                                          res.min_thickness_formed_mm.z()};
  report["mirrored"] = o.print.mirrored();
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : res.stages) stages.push_back({{"stage", s.name}, {"wall_time_s", s.wall_time_s}});
  report["stages"] = stages;
  report["total_wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count();
  report["warnings"] = res.warnings;
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : res.files) files.push_back(fs::path(f).filename().string());
  files.push_back("report.json");
  report["files"] = files;
  {
    std::ofstream f(out("report.json"));
    f << report.dump(2) << "\n";
    if (!f) throw sim::Error(out("report.json") + ": cannot write");
  }
  wrote(out("report.json"));
  return res;
}

}  // namespace tf::host
