// Server ↔ tick exchange (see host_mailbox.hpp): the tick side uses try_lock only.
#include "tf/fw/host_mailbox.hpp"

namespace tf::fw {

HostMailbox::HostMailbox(const Recipe& initial) : recipe_(initial) {}

bool HostMailbox::post_command(Command c) {
  std::lock_guard lock(host_m_);
  if (count_ == static_cast<int>(queue_.size())) return false;
  queue_[static_cast<std::size_t>((head_ + count_) % static_cast<int>(queue_.size()))] = c;
  ++count_;
  return true;
}

Recipe HostMailbox::staged_recipe() const {
  std::lock_guard lock(host_m_);
  return recipe_;
}

void HostMailbox::stage_recipe(const Recipe& r) {
  std::lock_guard lock(host_m_);
  recipe_ = r;
}

StatusSnapshot HostMailbox::latest() const {
  std::lock_guard lock(status_m_);
  return status_;
}

void HostMailbox::collect(Inputs& in) {
  in.heartbeat = heartbeat_.load(std::memory_order_relaxed);
  in.command = Command::kNone;
  std::unique_lock lock(host_m_, std::try_to_lock);
  if (!lock.owns_lock()) {
    skipped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  in.recipe = recipe_;
  if (count_ > 0) {
    in.command = queue_[static_cast<std::size_t>(head_)];
    head_ = (head_ + 1) % static_cast<int>(queue_.size());
    --count_;
  }
}

void HostMailbox::publish(const Outputs& out, const Inputs& in, std::uint64_t tick, std::uint64_t watchdog_feeds) {
  std::unique_lock lock(status_m_, std::try_to_lock);
  if (!lock.owns_lock()) {
    skipped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  status_.out = out;
  status_.in = in;
  status_.tick = tick;
  status_.watchdog_feeds = watchdog_feeds;
}

}  // namespace tf::fw
