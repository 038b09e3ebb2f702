#pragma once
// Named status objects (controller, heaters, vacuum, platform, switches, fault, cycle,
// alignment, jobs, batch) that clients query whole or subscribe to, in the shape of
// Moonraker's printer objects: a subscriber first gets a full snapshot of the objects it named,
// then only the fields that changed, at most every min_interval_s (0.25 s by default).
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tf::host::daemon {

class StatusHub {
 public:
  // Replaces the fields of one object given in `fields` (others stay); wakes subscribers if
  // anything changed.
  void update(const std::string& object, const nlohmann::json& fields);
  // Replaces several objects at once ({name: object, ...}), waking subscribers once.
  void update_many(const nlohmann::json& objects);
  nlohmann::json get(const std::string& object) const;
  // {name: object} for the names given (all when empty); throws std::out_of_range naming an
  // unknown object.
  nlohmann::json query(const std::vector<std::string>& names) const;
  std::vector<std::string> names() const;
  std::uint64_t version() const;
  void close();  // wakes every waiting subscriber for shutdown

  class Subscription {
   public:
    Subscription(StatusHub& hub, std::vector<std::string> names, double min_interval_s);
    // The full snapshot of the subscribed objects (call first).
    nlohmann::json initial();
    // Waits up to timeout_s for changes; returns {object: {changed fields}} or nullopt on
    // timeout / hub closed. Never returns an empty diff.
    std::optional<nlohmann::json> next(double timeout_s);

   private:
    StatusHub& hub_;
    std::vector<std::string> names_;
    double min_interval_s_;
    nlohmann::json sent_ = nlohmann::json::object();
    std::uint64_t seen_version_ = 0;
    double last_send_s_ = 0;
  };

 private:
  bool apply(const std::string& object, const nlohmann::json& fields);
  mutable std::mutex mu_;
  std::condition_variable cv_;
  nlohmann::json objects_ = nlohmann::json::object();
  std::uint64_t version_ = 0;
  bool closed_ = false;
};

}  // namespace tf::host::daemon
