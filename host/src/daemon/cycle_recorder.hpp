#pragma once
// Records form cycles from the controller's snapshots: telemetry at telemetry_hz, peaks
// (sheet temperature, lowest chamber pressure, heater power) and energy, and the cycle's end
// with its real outcome (done → completed, aborted → cancelled, fault → error + cause).
//
// Crash safety: the cycle row is written before the start command, telemetry and peaks are
// flushed every second in a transaction, so after a SIGKILL the next daemon finds the row
// `in_progress` and completes it from the controller's state and cycle counter when the link
// comes up (recover()).
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon/controller_link.hpp"
#include "daemon/store.hpp"

namespace tf::host::daemon {

class CycleRecorder {
 public:
  // on_end(cycle_id, status) runs on the link thread after the row is final.
  using EndFn = std::function<void(std::int64_t, const std::string&)>;
  CycleRecorder(Store& store, double telemetry_hz, EndFn on_end);

  // Adopts rows left in_progress by a previous run: the newest becomes the open cycle (its
  // outcome decided by the next connected snapshot), older ones end as interrupted.
  void recover();
  // The API opens a cycle before writing the start command; cancel() removes it if the
  // controller refused.
  void open(std::int64_t cycle_id, std::uint32_t controller_count_at_start);
  void cancel(std::int64_t cycle_id);
  std::optional<std::int64_t> open_cycle() const;

  // Called with every snapshot (link thread). Returns the "cycle" status object.
  nlohmann::json on_snapshot(const ControllerSnapshot& s, double platform_position_mm);

 private:
  void finish(const ControllerSnapshot& s, const std::string& status, const std::string& end_state);
  void flush();
  Store& store_;
  double period_s_;
  EndFn on_end_;
  mutable std::mutex mu_;
  std::optional<std::int64_t> id_;
  std::uint32_t count_at_start_ = 0;
  bool seen_running_ = false, recovering_ = false;
  double started_steady_s_ = 0, last_sample_s_ = 0, last_flush_s_ = 0, last_power_s_ = 0;
  nlohmann::json peaks_;
  std::vector<std::pair<double, nlohmann::json>> pending_;
  std::int64_t samples_ = 0;
  nlohmann::json last_result_ = nullptr;
};

}  // namespace tf::host::daemon
