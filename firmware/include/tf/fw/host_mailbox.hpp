#pragma once
// The exchange between the Modbus server threads and the control tick. The server side may
// block briefly on its own mutexes; the tick side only ever try_locks (it skips an exchange
// rather than wait: a queued command is delivered on a later tick, a missed status publish
// is replaced by the next one). The heartbeat is a plain atomic.
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>

#include "tf/fw/control_core.hpp"

namespace tf::fw {

struct StatusSnapshot {
  Outputs out{};
  Inputs in{};
  std::uint64_t tick = 0;
};

class HostMailbox {
 public:
  explicit HostMailbox(const Recipe& initial = Recipe{});
  // --- server side ---
  bool post_command(Command c);  // false: queue full (8 pending)
  void heartbeat(std::uint32_t value) { heartbeat_.store(value, std::memory_order_relaxed); }
  std::uint32_t heartbeat_value() const { return heartbeat_.load(std::memory_order_relaxed); }
  Recipe staged_recipe() const;
  void stage_recipe(const Recipe& r);
  // Read-modify-write of the staged recipe under one lock: two clients writing different
  // fields at once both land (a copy-edit-store would lose one of them).
  template <class Edit>
  void edit_recipe(Edit&& edit) {
    std::lock_guard lock(host_m_);
    edit(recipe_);
  }
  StatusSnapshot latest() const;
  // --- tick side (never blocks) ---
  // Copies the staged recipe, the heartbeat and at most one pending command into `in`.
  void collect(Inputs& in);
  void publish(const Outputs& out, const Inputs& in, std::uint64_t tick);
  std::uint64_t skipped_exchanges() const { return skipped_.load(std::memory_order_relaxed); }

 private:
  mutable std::mutex host_m_;
  Recipe recipe_;
  std::array<Command, 8> queue_{};
  int head_ = 0, count_ = 0;
  std::atomic<std::uint32_t> heartbeat_{0};
  mutable std::mutex status_m_;
  StatusSnapshot status_{};
  std::atomic<std::uint64_t> skipped_{0};
};

}  // namespace tf::fw
