#include "daemon/status_hub.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

namespace tf::host::daemon {

namespace {
double mono_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

bool StatusHub::apply(const std::string& object, const nlohmann::json& fields) {
  auto& o = objects_[object];
  if (o.is_null()) o = nlohmann::json::object();
  bool changed = false;
  for (const auto& [k, v] : fields.items()) {
    if (!o.contains(k) || o[k] != v) {
      o[k] = v;
      changed = true;
    }
  }
  return changed;
}

void StatusHub::update(const std::string& object, const nlohmann::json& fields) {
  std::lock_guard lk(mu_);
  if (apply(object, fields)) {
    ++version_;
    cv_.notify_all();
  }
}

void StatusHub::update_many(const nlohmann::json& objects) {
  std::lock_guard lk(mu_);
  bool changed = false;
  for (const auto& [name, fields] : objects.items()) changed = apply(name, fields) || changed;
  if (changed) {
    ++version_;
    cv_.notify_all();
  }
}

nlohmann::json StatusHub::get(const std::string& object) const {
  std::lock_guard lk(mu_);
  return objects_.contains(object) ? objects_[object] : nlohmann::json::object();
}

nlohmann::json StatusHub::query(const std::vector<std::string>& names) const {
  std::lock_guard lk(mu_);
  if (names.empty()) return objects_;
  nlohmann::json out = nlohmann::json::object();
  for (const auto& n : names) {
    if (!objects_.contains(n)) {
      std::string known;
      for (const auto& [k, v] : objects_.items()) known += (known.empty() ? "" : ", ") + k;
      throw std::out_of_range("unknown status object \"" + n + "\" (known: " + known + ")");
    }
    out[n] = objects_[n];
  }
  return out;
}

std::vector<std::string> StatusHub::names() const {
  std::lock_guard lk(mu_);
  std::vector<std::string> v;
  for (const auto& [k, _] : objects_.items()) v.push_back(k);
  return v;
}

std::uint64_t StatusHub::version() const {
  std::lock_guard lk(mu_);
  return version_;
}

void StatusHub::close() {
  std::lock_guard lk(mu_);
  closed_ = true;
  cv_.notify_all();
}

StatusHub::Subscription::Subscription(StatusHub& hub, std::vector<std::string> names, double min_interval_s)
    : hub_(hub), names_(std::move(names)), min_interval_s_(min_interval_s) {
  if (names_.empty()) names_ = hub_.names();
}

nlohmann::json StatusHub::Subscription::initial() {
  std::lock_guard lk(hub_.mu_);
  seen_version_ = hub_.version_;
  nlohmann::json out = nlohmann::json::object();
  for (const auto& n : names_) out[n] = hub_.objects_.contains(n) ? hub_.objects_[n] : nlohmann::json::object();
  sent_ = out;
  last_send_s_ = mono_s();
  return out;
}

std::optional<nlohmann::json> StatusHub::Subscription::next(double timeout_s) {
  const double deadline = mono_s() + timeout_s;
  // Rate limit: no update sooner than min_interval_s after the previous one.
  const double earliest = last_send_s_ + min_interval_s_;
  if (earliest > mono_s()) std::this_thread::sleep_for(std::chrono::duration<double>(std::min(earliest, deadline) - mono_s()));
  std::unique_lock lk(hub_.mu_);
  while (true) {
    if (hub_.closed_) return std::nullopt;
    if (hub_.version_ != seen_version_) {
      seen_version_ = hub_.version_;
      nlohmann::json diff = nlohmann::json::object();
      for (const auto& n : names_) {
        if (!hub_.objects_.contains(n)) continue;
        const auto& cur = hub_.objects_[n];
        auto& old = sent_[n];
        for (const auto& [k, v] : cur.items()) {
          if (!old.contains(k) || old[k] != v) {
            diff[n][k] = v;
            old[k] = v;
          }
        }
      }
      if (!diff.empty()) {
        last_send_s_ = mono_s();
        return diff;
      }
    }
    const double left = deadline - mono_s();
    if (left <= 0) return std::nullopt;
    hub_.cv_.wait_for(lk, std::chrono::duration<double>(left));
  }
}

}  // namespace tf::host::daemon
