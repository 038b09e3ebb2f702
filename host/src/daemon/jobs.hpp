#pragma once
// Jobs: an uploaded model (with its material and texture files) that `prepare` turns into the
// print, molds, formed sheet, preview and thickness map, run one at a time in a worker thread
// with progress and cancel. Files live in DATA/jobs/ID/input and DATA/jobs/ID/out.
//
// An upload is written to DATA/incoming/RANDOM first, checked (size, checksum, names, the model
// imports), and only then renamed into place and recorded: a refused upload leaves nothing.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/status_hub.hpp"
#include "daemon/store.hpp"

namespace tf::host::daemon {

struct UploadedFile {
  std::string filename;
  std::string content;
};

class JobManager {
 public:
  JobManager(Store& store, StatusHub& hub, std::filesystem::path data_dir);
  ~JobManager();
  void start();
  void stop();

  // Throws ApiError (400 bad names/params, 413 too large, 422 checksum or import failure).
  nlohmann::json create(const std::string& name, const UploadedFile& model, const std::vector<UploadedFile>& assets,
                        const nlohmann::json& params, const std::string& client_sha256, const std::string& user);
  void cancel(std::int64_t id);
  void remove(std::int64_t id);
  nlohmann::json get(std::int64_t id);
  // The path of one output file (confined to the job's out folder), or ApiError 404/400.
  std::filesystem::path output_file(std::int64_t id, const std::string& relative);

 private:
  void run();
  void publish();
  Store& store_;
  StatusHub& hub_;
  std::filesystem::path data_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::int64_t> queue_;
  std::int64_t running_ = 0;
  std::atomic<bool> cancel_running_{false}, stop_{false};
  std::uint64_t changes_ = 0;
  std::thread worker_;
};

}  // namespace tf::host::daemon
