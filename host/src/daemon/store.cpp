#include "daemon/store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <stdexcept>
#include <variant>

namespace tf::host::daemon {

double now_epoch_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

namespace {

using Value = std::variant<std::nullptr_t, std::int64_t, double, std::string>;

// One prepared statement: bind, step, read rows as JSON objects (column name → value; columns
// ending in _json are parsed back into JSON).
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &st_, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("store: cannot prepare \"") + sql + "\": " + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt& bind(std::initializer_list<Value> values) {
    int i = 1;
    for (const auto& v : values) {
      if (std::holds_alternative<std::nullptr_t>(v)) sqlite3_bind_null(st_, i);
      else if (auto* n = std::get_if<std::int64_t>(&v)) sqlite3_bind_int64(st_, i, *n);
      else if (auto* d = std::get_if<double>(&v)) sqlite3_bind_double(st_, i, *d);
      else {
        const auto& s = std::get<std::string>(v);
        sqlite3_bind_text(st_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
      }
      ++i;
    }
    return *this;
  }
  void run() {
    int rc;
    while ((rc = sqlite3_step(st_)) == SQLITE_ROW) {
    }
    sqlite3_reset(st_);  // ready to bind and run again
    check_done(rc);
  }
  std::vector<nlohmann::json> rows() {
    std::vector<nlohmann::json> out;
    int rc;
    while ((rc = sqlite3_step(st_)) == SQLITE_ROW) out.push_back(row());
    check_done(rc);
    return out;
  }
  std::optional<nlohmann::json> one() {
    auto r = rows();
    if (r.empty()) return std::nullopt;
    return r.front();
  }

 private:
  void check_done(int rc) {
    if (rc != SQLITE_DONE) throw std::runtime_error(std::string("store: ") + sqlite3_errmsg(db_));
  }
  nlohmann::json row() {
    nlohmann::json j = nlohmann::json::object();
    const int n = sqlite3_column_count(st_);
    for (int c = 0; c < n; ++c) {
      std::string name = sqlite3_column_name(st_, c);
      switch (sqlite3_column_type(st_, c)) {
        case SQLITE_INTEGER: j[name] = static_cast<std::int64_t>(sqlite3_column_int64(st_, c)); break;
        case SQLITE_FLOAT: j[name] = sqlite3_column_double(st_, c); break;
        case SQLITE_NULL: j[name] = nullptr; break;
        default: {
          std::string s(reinterpret_cast<const char*>(sqlite3_column_text(st_, c)),
                        static_cast<std::size_t>(sqlite3_column_bytes(st_, c)));
          if (name.size() > 5 && name.ends_with("_json")) {
            j[name.substr(0, name.size() - 5)] = nlohmann::json::parse(s, nullptr, false);
          } else {
            j[name] = std::move(s);
          }
        }
      }
    }
    return j;
  }
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
};

const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS recipes (
  id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, fields_json TEXT NOT NULL,
  created_at REAL NOT NULL, updated_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS batches (
  id INTEGER PRIMARY KEY, recipe_id INTEGER NOT NULL, count INTEGER NOT NULL, done INTEGER NOT NULL DEFAULT 0,
  status TEXT NOT NULL, user TEXT NOT NULL, created_at REAL NOT NULL, updated_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS cycles (
  id INTEGER PRIMARY KEY, recipe_id INTEGER, batch_id INTEGER, user TEXT NOT NULL,
  recipe_json TEXT NOT NULL, alignment_json TEXT NOT NULL DEFAULT 'null',
  status TEXT NOT NULL, end_state TEXT, fault_json TEXT NOT NULL DEFAULT 'null', peaks_json TEXT NOT NULL DEFAULT '{}',
  controller_count_at_start INTEGER NOT NULL, started_at REAL NOT NULL, ended_at REAL);
CREATE INDEX IF NOT EXISTS cycles_status ON cycles(status);
CREATE TABLE IF NOT EXISTS telemetry (
  cycle_id INTEGER NOT NULL, t_s REAL NOT NULL, sample_json TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS telemetry_cycle ON telemetry(cycle_id);
CREATE TABLE IF NOT EXISTS jobs (
  id INTEGER PRIMARY KEY, name TEXT NOT NULL, dir TEXT NOT NULL, sha256 TEXT NOT NULL, bytes INTEGER NOT NULL,
  params_json TEXT NOT NULL, status TEXT NOT NULL, progress REAL NOT NULL DEFAULT 0, stage TEXT NOT NULL DEFAULT '',
  outputs_json TEXT NOT NULL DEFAULT '[]', error TEXT NOT NULL DEFAULT '', user TEXT NOT NULL,
  created_at REAL NOT NULL, updated_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS users (
  name TEXT PRIMARY KEY, role TEXT NOT NULL, password_hash TEXT NOT NULL, created_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS api_keys (
  id INTEGER PRIMARY KEY, name TEXT NOT NULL, role TEXT NOT NULL, key_hash TEXT NOT NULL UNIQUE, created_at REAL NOT NULL);
CREATE TABLE IF NOT EXISTS audit (
  id INTEGER PRIMARY KEY, at REAL NOT NULL, user TEXT NOT NULL, action TEXT NOT NULL, detail_json TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);
)SQL";

}  // namespace

Store::Store(const std::string& path) : path_(path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr) !=
      SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error(path + ": cannot open the database: " + msg + " (check --data and its permissions)");
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=FULL");
  exec("PRAGMA foreign_keys=ON");
  exec(kSchema);
}

Store::~Store() { sqlite3_close(db_); }

void Store::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error(path_ + ": " + msg);
  }
}

// ---------------------------------------------------------------- recipes
std::int64_t Store::insert_recipe(const std::string& name, const nlohmann::json& recipe) {
  std::lock_guard lk(mu_);
  const double t = now_epoch_s();
  Stmt(db_, "INSERT INTO recipes(name, fields_json, created_at, updated_at) VALUES(?,?,?,?)")
      .bind({name, recipe.dump(), t, t})
      .run();
  return sqlite3_last_insert_rowid(db_);
}

void Store::update_recipe(std::int64_t id, const std::string& name, const nlohmann::json& recipe) {
  std::lock_guard lk(mu_);
  Stmt(db_, "UPDATE recipes SET name=?, fields_json=?, updated_at=? WHERE id=?")
      .bind({name, recipe.dump(), now_epoch_s(), id})
      .run();
}

bool Store::delete_recipe(std::int64_t id) {
  std::lock_guard lk(mu_);
  Stmt(db_, "DELETE FROM recipes WHERE id=?").bind({id}).run();
  return sqlite3_changes(db_) > 0;
}

std::optional<nlohmann::json> Store::recipe(std::int64_t id) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM recipes WHERE id=?").bind({id}).one();
}

std::optional<nlohmann::json> Store::recipe_by_name(const std::string& name) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM recipes WHERE name=?").bind({name}).one();
}

nlohmann::json Store::recipes() {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM recipes ORDER BY name").rows();
}

// ---------------------------------------------------------------- cycles
std::int64_t Store::insert_cycle(const nlohmann::json& recipe_snapshot, std::optional<std::int64_t> recipe_id,
                                 std::optional<std::int64_t> batch_id, std::uint32_t controller_count_at_start,
                                 const nlohmann::json& alignment, const std::string& user) {
  std::lock_guard lk(mu_);
  Value rid = recipe_id ? Value(*recipe_id) : Value(nullptr);
  Value bid = batch_id ? Value(*batch_id) : Value(nullptr);
  Stmt(db_,
       "INSERT INTO cycles(recipe_id, batch_id, user, recipe_json, alignment_json, status, controller_count_at_start, "
       "started_at) VALUES(?,?,?,?,?,'in_progress',?,?)")
      .bind({rid, bid, user, recipe_snapshot.dump(), alignment.dump(), static_cast<std::int64_t>(controller_count_at_start),
             now_epoch_s()})
      .run();
  return sqlite3_last_insert_rowid(db_);
}

void Store::finish_cycle(std::int64_t id, const std::string& status, const nlohmann::json& fault,
                         const nlohmann::json& peaks, const std::string& end_state) {
  std::lock_guard lk(mu_);
  Stmt(db_, "UPDATE cycles SET status=?, fault_json=?, peaks_json=?, end_state=?, ended_at=? WHERE id=?")
      .bind({status, fault.dump(), peaks.dump(), end_state, now_epoch_s(), id})
      .run();
}

void Store::update_cycle_peaks(std::int64_t id, const nlohmann::json& peaks) {
  std::lock_guard lk(mu_);
  Stmt(db_, "UPDATE cycles SET peaks_json=? WHERE id=?").bind({peaks.dump(), id}).run();
}

void Store::delete_cycle(std::int64_t id) {
  std::lock_guard lk(mu_);
  Stmt(db_, "DELETE FROM telemetry WHERE cycle_id=?").bind({id}).run();
  Stmt(db_, "DELETE FROM cycles WHERE id=?").bind({id}).run();
}

void Store::add_telemetry(std::int64_t cycle_id, double t_s, const nlohmann::json& sample) {
  add_telemetry_batch(cycle_id, {{t_s, sample}});
}

void Store::add_telemetry_batch(std::int64_t cycle_id, const std::vector<std::pair<double, nlohmann::json>>& samples) {
  std::lock_guard lk(mu_);
  exec("BEGIN");
  try {
    Stmt st(db_, "INSERT INTO telemetry(cycle_id, t_s, sample_json) VALUES(?,?,?)");
    for (const auto& [t, s] : samples) {
      st.bind({cycle_id, t, s.dump()}).run();
    }
    exec("COMMIT");
  } catch (...) {
    exec("ROLLBACK");
    throw;
  }
}

std::optional<nlohmann::json> Store::cycle(std::int64_t id) {
  std::lock_guard lk(mu_);
  auto c = Stmt(db_, "SELECT * FROM cycles WHERE id=?").bind({id}).one();
  if (c) {
    auto n = Stmt(db_, "SELECT COUNT(*) AS n FROM telemetry WHERE cycle_id=?").bind({id}).one();
    (*c)["telemetry_samples"] = (*n)["n"];
  }
  return c;
}

nlohmann::json Store::cycle_telemetry(std::int64_t id, std::int64_t after_index) {
  std::lock_guard lk(mu_);
  auto rows = Stmt(db_, "SELECT rowid AS i, t_s, sample_json FROM telemetry WHERE cycle_id=? AND rowid>? ORDER BY rowid")
                  .bind({id, after_index})
                  .rows();
  nlohmann::json out = nlohmann::json::array();
  for (auto& r : rows) {
    nlohmann::json s = r["sample"];
    s["t_s"] = r["t_s"];
    s["index"] = r["i"];
    out.push_back(std::move(s));
  }
  return out;
}

nlohmann::json Store::cycles(int limit, int offset) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM cycles ORDER BY id DESC LIMIT ? OFFSET ?")
      .bind({static_cast<std::int64_t>(limit), static_cast<std::int64_t>(offset)})
      .rows();
}

std::vector<std::int64_t> Store::cycles_in_progress() {
  std::lock_guard lk(mu_);
  std::vector<std::int64_t> ids;
  for (auto& r : Stmt(db_, "SELECT id FROM cycles WHERE status='in_progress' ORDER BY id").rows())
    ids.push_back(r["id"].get<std::int64_t>());
  return ids;
}

nlohmann::json Store::cycle_totals() {
  std::lock_guard lk(mu_);
  auto t = Stmt(db_,
                "SELECT COUNT(*) AS total_cycles, "
                "SUM(status='completed') AS completed, SUM(status='cancelled') AS cancelled, "
                "SUM(status='error') AS error, SUM(status='interrupted') AS interrupted, "
                "COALESCE(SUM(ended_at-started_at),0) AS total_time_s, COALESCE(MAX(ended_at-started_at),0) AS longest_cycle_s "
                "FROM cycles WHERE status!='in_progress'")
               .one();
  nlohmann::json j = *t;
  double energy = 0;
  for (auto& r : Stmt(db_, "SELECT peaks_json FROM cycles WHERE status!='in_progress'").rows())
    energy += r["peaks"].value("energy_wh", 0.0);
  j["total_energy_wh"] = energy;
  for (const char* k : {"completed", "cancelled", "error", "interrupted"})
    if (j[k].is_null()) j[k] = 0;
  return j;
}

// ---------------------------------------------------------------- batches
std::int64_t Store::insert_batch(std::int64_t recipe_id, int count, const std::string& user) {
  std::lock_guard lk(mu_);
  const double t = now_epoch_s();
  Stmt(db_, "INSERT INTO batches(recipe_id, count, status, user, created_at, updated_at) VALUES(?,?,'running',?,?,?)")
      .bind({recipe_id, static_cast<std::int64_t>(count), user, t, t})
      .run();
  return sqlite3_last_insert_rowid(db_);
}

void Store::update_batch(std::int64_t id, int done, const std::string& status) {
  std::lock_guard lk(mu_);
  Stmt(db_, "UPDATE batches SET done=?, status=?, updated_at=? WHERE id=?")
      .bind({static_cast<std::int64_t>(done), status, now_epoch_s(), id})
      .run();
}

void Store::delete_batch(std::int64_t id) {
  std::lock_guard lk(mu_);
  Stmt(db_, "DELETE FROM batches WHERE id=?").bind({id}).run();
}

std::optional<nlohmann::json> Store::batch(std::int64_t id) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM batches WHERE id=?").bind({id}).one();
}

std::optional<nlohmann::json> Store::open_batch() {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM batches WHERE status NOT IN ('completed','cancelled','error') ORDER BY id DESC LIMIT 1")
      .one();
}

// ---------------------------------------------------------------- jobs
std::int64_t Store::insert_job(const std::string& name, const std::string& dir, const std::string& sha256,
                               std::int64_t bytes, const nlohmann::json& params, const std::string& user) {
  std::lock_guard lk(mu_);
  const double t = now_epoch_s();
  Stmt(db_,
       "INSERT INTO jobs(name, dir, sha256, bytes, params_json, status, user, created_at, updated_at) "
       "VALUES(?,?,?,?,?,'queued',?,?,?)")
      .bind({name, dir, sha256, bytes, params.dump(), user, t, t})
      .run();
  return sqlite3_last_insert_rowid(db_);
}

void Store::update_job(std::int64_t id, const std::string& status, double progress, const std::string& stage,
                       const nlohmann::json& outputs, const std::string& error) {
  std::lock_guard lk(mu_);
  Stmt(db_, "UPDATE jobs SET status=?, progress=?, stage=?, outputs_json=?, error=?, updated_at=? WHERE id=?")
      .bind({status, progress, stage, outputs.dump(), error, now_epoch_s(), id})
      .run();
}

std::optional<nlohmann::json> Store::job(std::int64_t id) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM jobs WHERE id=?").bind({id}).one();
}

nlohmann::json Store::jobs() {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM jobs ORDER BY id DESC").rows();
}

bool Store::delete_job(std::int64_t id) {
  std::lock_guard lk(mu_);
  Stmt(db_, "DELETE FROM jobs WHERE id=?").bind({id}).run();
  return sqlite3_changes(db_) > 0;
}

// ---------------------------------------------------------------- users, keys
void Store::upsert_user(const std::string& name, const std::string& role, const std::string& password_hash) {
  std::lock_guard lk(mu_);
  Stmt(db_,
       "INSERT INTO users(name, role, password_hash, created_at) VALUES(?,?,?,?) "
       "ON CONFLICT(name) DO UPDATE SET role=excluded.role, password_hash=excluded.password_hash")
      .bind({name, role, password_hash, now_epoch_s()})
      .run();
}

std::optional<nlohmann::json> Store::user(const std::string& name) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM users WHERE name=?").bind({name}).one();
}

nlohmann::json Store::users() {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT name, role, created_at FROM users ORDER BY name").rows();
}

std::int64_t Store::insert_api_key(const std::string& name, const std::string& role, const std::string& key_hash) {
  std::lock_guard lk(mu_);
  Stmt(db_, "INSERT INTO api_keys(name, role, key_hash, created_at) VALUES(?,?,?,?)")
      .bind({name, role, key_hash, now_epoch_s()})
      .run();
  return sqlite3_last_insert_rowid(db_);
}

std::optional<nlohmann::json> Store::api_key_by_hash(const std::string& key_hash) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT id, name, role FROM api_keys WHERE key_hash=?").bind({key_hash}).one();
}

nlohmann::json Store::api_keys() {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT id, name, role, created_at FROM api_keys ORDER BY id").rows();
}

bool Store::delete_api_key(std::int64_t id) {
  std::lock_guard lk(mu_);
  Stmt(db_, "DELETE FROM api_keys WHERE id=?").bind({id}).run();
  return sqlite3_changes(db_) > 0;
}

// ---------------------------------------------------------------- audit, settings
void Store::audit(const std::string& user, const std::string& action, const nlohmann::json& detail) {
  std::lock_guard lk(mu_);
  Stmt(db_, "INSERT INTO audit(at, user, action, detail_json) VALUES(?,?,?,?)")
      .bind({now_epoch_s(), user, action, detail.dump()})
      .run();
}

nlohmann::json Store::audit_log(int limit) {
  std::lock_guard lk(mu_);
  return Stmt(db_, "SELECT * FROM audit ORDER BY id DESC LIMIT ?").bind({static_cast<std::int64_t>(limit)}).rows();
}

std::optional<std::string> Store::setting(const std::string& key) {
  std::lock_guard lk(mu_);
  auto r = Stmt(db_, "SELECT value FROM settings WHERE key=?").bind({key}).one();
  if (!r) return std::nullopt;
  return (*r)["value"].get<std::string>();
}

void Store::set_setting(const std::string& key, const std::string& value) {
  std::lock_guard lk(mu_);
  Stmt(db_, "INSERT INTO settings(key, value) VALUES(?,?) ON CONFLICT(key) DO UPDATE SET value=excluded.value")
      .bind({key, value})
      .run();
}

}  // namespace tf::host::daemon
