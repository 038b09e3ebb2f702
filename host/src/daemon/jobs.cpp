#include "daemon/jobs.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>

#include "daemon/api_error.hpp"
#include "daemon/auth.hpp"
#include "daemon/paths.hpp"
#include "tf/host/prepare.hpp"
#include "tf/sim/error.hpp"
#include "tf/sim/mesh/mesh_io.hpp"

namespace tf::host::daemon {

namespace fs = std::filesystem;

namespace {

struct JobCancelled {};

// The prepare options a client may set; anything else is refused by name.
PrepareOptions prepare_options(const nlohmann::json& params) {
  PrepareOptions o;
  o.triangles = 2000;
  if (!params.is_object()) throw ApiError(400, "job params must be a JSON object, e.g. {\"triangles\": 2000}");
  for (const auto& [k, v] : params.items()) {
    auto number = [&](double lo, double hi) {
      if (!v.is_number() || v.get<double>() < lo || v.get<double>() > hi)
        throw ApiError(400, "job param \"" + k + "\" must be a number in " + std::to_string(lo) + " .. " + std::to_string(hi));
      return v.get<double>();
    };
    if (k == "triangles") o.triangles = static_cast<int>(number(50, 200000));
    else if (k == "fit_mm") o.fit_mm = number(1, 2000);
    else if (k == "dpi") o.print.dpi = number(30, 1200);
    else if (k == "max_wall_time_s") o.max_wall_time_s = number(0, 86400);
    else if (k == "up") {
      if (!v.is_string()) throw ApiError(400, "job param \"up\" must be an axis such as \"z\" or \"-y\"");
      o.up = v.get<std::string>();
    } else if (k == "process") {
      if (!v.is_string()) throw ApiError(400, "job param \"process\" must be \"transfer-paper\" or \"direct\"");
      try {
        o.print.process = parse_process(v.get<std::string>(), "job param \"process\"");
      } catch (const sim::Error& e) {
        throw ApiError(400, e.what());
      }
    } else {
      throw ApiError(400, "unknown job param \"" + k + "\" (known: triangles, fit_mm, dpi, max_wall_time_s, up, process)");
    }
  }
  return o;
}

void write_file(const fs::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw ApiError(507, "cannot write " + p.string() + " (disk full?)");
}

}  // namespace

JobManager::JobManager(Store& store, StatusHub& hub, fs::path data_dir) : store_(store), hub_(hub), data_(std::move(data_dir)) {
  fs::create_directories(data_ / "jobs");
  fs::create_directories(data_ / "incoming");
  for (auto& e : fs::directory_iterator(data_ / "incoming")) fs::remove_all(e.path());  // leftovers of a crash
  for (auto& j : store_.jobs()) {
    const std::string st = j["status"];
    if (st == "running" || st == "queued") {
      queue_.push_back(j["id"].get<std::int64_t>());
      store_.update_job(j["id"], "queued", 0, "requeued after a daemon restart", nlohmann::json::array(), "");
    }
  }
}

JobManager::~JobManager() { stop(); }

void JobManager::start() {
  worker_ = std::thread([this] { run(); });
  publish();
}

void JobManager::stop() {
  stop_ = true;
  cancel_running_ = true;
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void JobManager::publish() {
  std::lock_guard lk(mu_);
  hub_.update("jobs", {{"queued", queue_.size()}, {"running_id", running_ ? nlohmann::json(running_) : nlohmann::json(nullptr)},
                       {"changes", ++changes_}});
}

nlohmann::json JobManager::create(const std::string& name, const UploadedFile& model, const std::vector<UploadedFile>& assets,
                                  const nlohmann::json& params, const std::string& client_sha256, const std::string& user) {
  const PrepareOptions check = prepare_options(params);
  (void)check;
  for (const auto* f : [&] {
         std::vector<const UploadedFile*> all{&model};
         for (const auto& a : assets) all.push_back(&a);
         return all;
       }()) {
    if (auto why = refuse_component(f->filename)) throw ApiError(400, "upload file name refused: " + *why + ": rename the file");
  }
  if (model.content.empty()) throw ApiError(400, "the model file \"" + model.filename + "\" is empty");
  const std::string sha = sha256_hex(model.content);
  if (!client_sha256.empty() && client_sha256 != sha)
    throw ApiError(422, "checksum mismatch for \"" + model.filename + "\": the client sent sha256 " + client_sha256 +
                            " but the daemon received " + sha + ": upload it again");
  const fs::path incoming = data_ / "incoming" / random_token(8);
  fs::create_directories(incoming / "input");
  try {
    write_file(incoming / "input" / model.filename, model.content);
    for (const auto& a : assets) write_file(incoming / "input" / a.filename, a.content);
    try {
      const auto mesh = sim::load_model((incoming / "input" / model.filename).string());
      if (mesh.num_faces() == 0)
        throw ApiError(422, "the model \"" + model.filename + "\" has no faces: export it as a surface mesh (OBJ, STL, glTF, ...)");
    } catch (const ApiError&) {
      throw;
    } catch (const std::exception& e) {
      std::string msg = e.what();
      const std::string tmp = (incoming / "input").string() + "/";
      for (auto p = msg.find(tmp); p != std::string::npos; p = msg.find(tmp)) msg.erase(p, tmp.size());
      throw ApiError(422, "the model does not import: " + msg);
    }
    std::int64_t bytes = static_cast<std::int64_t>(model.content.size());
    for (const auto& a : assets) bytes += static_cast<std::int64_t>(a.content.size());
    nlohmann::json p = params;
    p["model_file"] = model.filename;
    const std::int64_t id = store_.insert_job(name.empty() ? model.filename : name, "", sha, bytes, p, user);
    const fs::path dir = data_ / "jobs" / std::to_string(id);
    fs::rename(incoming, dir);
    fs::create_directories(dir / "out");
    store_.update_job(id, "queued", 0, "", nlohmann::json::array(), "");
    {
      std::lock_guard lk(mu_);
      queue_.push_back(id);
    }
    cv_.notify_all();
    publish();
    return *store_.job(id);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(incoming, ec);
    throw;
  }
}

void JobManager::cancel(std::int64_t id) {
  auto j = store_.job(id);
  if (!j) throw ApiError(404, "no job " + std::to_string(id));
  std::lock_guard lk(mu_);
  if (running_ == id) {
    cancel_running_ = true;
    return;
  }
  auto it = std::find(queue_.begin(), queue_.end(), id);
  if (it == queue_.end()) throw ApiError(409, "job " + std::to_string(id) + " is not queued or running (status " + (*j)["status"].get<std::string>() + ")");
  queue_.erase(it);
  store_.update_job(id, "cancelled", 0, "", nlohmann::json::array(), "cancelled before it started");
}

void JobManager::remove(std::int64_t id) {
  auto j = store_.job(id);
  if (!j) throw ApiError(404, "no job " + std::to_string(id));
  {
    std::lock_guard lk(mu_);
    if (running_ == id || std::find(queue_.begin(), queue_.end(), id) != queue_.end())
      throw ApiError(409, "job " + std::to_string(id) + " is queued or running: cancel it first");
  }
  std::error_code ec;
  fs::remove_all(data_ / "jobs" / std::to_string(id), ec);
  store_.delete_job(id);
  publish();
}

nlohmann::json JobManager::get(std::int64_t id) {
  auto j = store_.job(id);
  if (!j) throw ApiError(404, "no job " + std::to_string(id));
  return *j;
}

fs::path JobManager::output_file(std::int64_t id, const std::string& relative) {
  // The path is checked before anything else, so a refused path says so whatever the job.
  std::string why;
  auto p = confined_path(data_ / "jobs" / std::to_string(id) / "out", relative, why);
  if (!p) throw ApiError(400, "download path refused: " + why);
  (void)get(id);
  if (!fs::is_regular_file(*p)) throw ApiError(404, "job " + std::to_string(id) + " has no file \"" + relative + "\"");
  return *p;
}

void JobManager::run() {
  while (!stop_) {
    std::int64_t id = 0;
    {
      std::unique_lock lk(mu_);
      cv_.wait(lk, [this] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      id = queue_.front();
      queue_.pop_front();
      running_ = id;
      cancel_running_ = false;
    }
    publish();
    auto job = store_.job(id);
    const fs::path dir = data_ / "jobs" / std::to_string(id);
    std::string status = "completed", error;
    nlohmann::json outputs = nlohmann::json::array();
    try {
      nlohmann::json params = (*job)["params"];
      const std::string model_file = params["model_file"];
      params.erase("model_file");
      PrepareOptions o = prepare_options(params);
      o.model_path = (dir / "input" / model_file).string();
      o.out_dir = (dir / "out").string();
      store_.update_job(id, "running", 0, "starting", outputs, "");
      auto last = std::chrono::steady_clock::now() - std::chrono::seconds(1);
      // Stages in prepare's order, each given an equal share of the bar.
      static const std::vector<std::string> order = {"load", "place", "mold", "simulate", "invert", "print", "preview", "thickness"};
      std::string stage_seen;
      int stage_index = 0;
      auto progress = [&](std::string_view stage, double fraction, std::string_view detail) {
        if (cancel_running_) throw JobCancelled{};
        if (stage != stage_seen) {
          stage_seen = std::string(stage);
          ++stage_index;
        }
        const auto now = std::chrono::steady_clock::now();
        if (now - last < std::chrono::milliseconds(300)) return;
        last = now;
        const double overall = std::min(0.99, (stage_index - 1 + std::clamp(fraction, 0.0, 1.0)) / static_cast<double>(order.size()));
        store_.update_job(id, "running", overall, std::string(stage) + (detail.empty() ? "" : ": " + std::string(detail)), outputs, "");
        hub_.update("jobs", {{"running_id", id}, {"progress", overall}, {"stage", std::string(stage)}});
      };
      const PrepareResult r = run_prepare(o, progress);
      for (const auto& f : r.files) {
        const fs::path p(f);
        if (fs::is_regular_file(p))
          outputs.push_back({{"name", fs::relative(p, dir / "out").string()}, {"bytes", fs::file_size(p)}});
      }
      nlohmann::json w = r.warnings;
      if (!r.mold_error.empty()) error = "mold: " + r.mold_error;
      if (!r.simulation_completed) error += std::string(error.empty() ? "" : "; ") + "the simulation did not complete";
      if (!r.warnings.empty()) spdlog::info("job {}: {} warnings", id, r.warnings.size());
    } catch (const JobCancelled&) {
      status = "cancelled";
      error = "cancelled by the operator";
    } catch (const std::exception& e) {
      status = "error";
      error = e.what();
    }
    store_.update_job(id, status, status == "completed" ? 1.0 : 0.0, status, outputs, error);
    spdlog::info("job {} {}{}", id, status, error.empty() ? "" : ": " + error);
    {
      std::lock_guard lk(mu_);
      running_ = 0;
    }
    hub_.update("jobs", {{"progress", nullptr}, {"stage", nullptr}});
    publish();
  }
}

}  // namespace tf::host::daemon
