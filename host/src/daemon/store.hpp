#pragma once
// The daemon's SQLite store in DATA/thermoformd.sqlite: jobs, recipes, cycles with their
// telemetry, batches, users and API keys, and the audit log of operator actions.
//
// WAL journal with synchronous=FULL: a committed transaction survives SIGKILL and power loss,
// and readers (the API threads) never block the writer (the cycle recorder). One connection,
// used under a mutex: SQLite serialises writers anyway, and the daemon's write rate (telemetry
// at a few Hz) is far below what one connection sustains.
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct sqlite3;

namespace tf::host::daemon {

// Wall-clock seconds since the epoch (what the store and the API write as *_at).
double now_epoch_s();

class Store {
 public:
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // --- recipes: {id, name, fields (the validated recipe JSON), created_at, updated_at}
  std::int64_t insert_recipe(const std::string& name, const nlohmann::json& recipe);
  void update_recipe(std::int64_t id, const std::string& name, const nlohmann::json& recipe);
  bool delete_recipe(std::int64_t id);
  std::optional<nlohmann::json> recipe(std::int64_t id);
  std::optional<nlohmann::json> recipe_by_name(const std::string& name);
  nlohmann::json recipes();

  // --- cycles
  std::int64_t insert_cycle(const nlohmann::json& recipe_snapshot, std::optional<std::int64_t> recipe_id,
                            std::optional<std::int64_t> batch_id, std::uint32_t controller_count_at_start,
                            const nlohmann::json& alignment, const std::string& user);
  // Ends the cycle: status completed | cancelled | error | interrupted, the fault (or null).
  void finish_cycle(std::int64_t id, const std::string& status, const nlohmann::json& fault,
                    const nlohmann::json& peaks, const std::string& end_state);
  void update_cycle_peaks(std::int64_t id, const nlohmann::json& peaks);
  // Removes a cycle whose start the controller refused (nothing of it stays behind).
  void delete_cycle(std::int64_t id);
  void add_telemetry(std::int64_t cycle_id, double t_s, const nlohmann::json& sample);
  void add_telemetry_batch(std::int64_t cycle_id, const std::vector<std::pair<double, nlohmann::json>>& samples);
  std::optional<nlohmann::json> cycle(std::int64_t id);
  nlohmann::json cycle_telemetry(std::int64_t id, std::int64_t after_index = -1);
  nlohmann::json cycles(int limit, int offset);
  std::vector<std::int64_t> cycles_in_progress();
  nlohmann::json cycle_totals();

  // --- batches
  std::int64_t insert_batch(std::int64_t recipe_id, int count, const std::string& user);
  void update_batch(std::int64_t id, int done, const std::string& status);
  void delete_batch(std::int64_t id);
  std::optional<nlohmann::json> batch(std::int64_t id);
  std::optional<nlohmann::json> open_batch();

  // --- jobs
  std::int64_t insert_job(const std::string& name, const std::string& dir, const std::string& sha256,
                          std::int64_t bytes, const nlohmann::json& params, const std::string& user);
  void update_job(std::int64_t id, const std::string& status, double progress, const std::string& stage,
                  const nlohmann::json& outputs, const std::string& error);
  std::optional<nlohmann::json> job(std::int64_t id);
  nlohmann::json jobs();
  bool delete_job(std::int64_t id);

  // --- users and API keys (hashes only; see auth.hpp)
  void upsert_user(const std::string& name, const std::string& role, const std::string& password_hash);
  std::optional<nlohmann::json> user(const std::string& name);
  nlohmann::json users();
  std::int64_t insert_api_key(const std::string& name, const std::string& role, const std::string& key_hash);
  std::optional<nlohmann::json> api_key_by_hash(const std::string& key_hash);
  nlohmann::json api_keys();
  bool delete_api_key(std::int64_t id);

  // --- audit log
  void audit(const std::string& user, const std::string& action, const nlohmann::json& detail);
  nlohmann::json audit_log(int limit);

  // Key-value settings (e.g. the console's layout), namespaced by the caller.
  std::optional<std::string> setting(const std::string& key);
  void set_setting(const std::string& key, const std::string& value);

 private:
  void exec(const char* sql);
  sqlite3* db_ = nullptr;
  std::recursive_mutex mu_;
  std::string path_;
};

}  // namespace tf::host::daemon
