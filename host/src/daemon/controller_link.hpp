#pragma once
// The daemon's link to the controller: one thread owns the Modbus client (libmodbus clients
// are not thread-safe), polls the controller's input registers, writes the heartbeat, and runs
// the commands the API queues. Registers are found by name in hal's one register table
// (tf/hal/controller_register_map.hpp), the table the controller itself serves.
//
// A lost link is shown (connected = false, the error, a count of lost links) and retried
// once a second; libmodbus reopens the connection on the next call.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tf/hal/modbus_client.hpp"

namespace tf::host::daemon {

// One poll of the controller, decoded on demand by register name.
struct ControllerSnapshot {
  bool connected = false;
  std::string link;        // "tcp 127.0.0.1:1502"
  std::string last_error;  // why the last poll failed ("" while connected)
  std::uint64_t polls = 0, lost_links = 0, reconnects = 0;
  double steady_s = 0;     // monotonic time of the poll
  double epoch_s = 0;      // wall time of the poll
  std::vector<std::uint16_t> inputs;  // every input register (the text range stays 0)
  std::string fault_remedy_text;      // decoded text registers (read when the fault changes)

  bool valid() const { return !inputs.empty(); }
  // Engineering value of an input register by its table name (0 when not polled yet).
  double value(std::string_view name) const;
  unsigned bits(std::string_view name) const { return static_cast<unsigned>(value(name)); }
  int state() const { return static_cast<int>(value("state")); }
  std::uint32_t cycle_count() const;
};

// Parses modbus-tcp://HOST:PORT or modbus-rtu:///dev/ttyX[?baud=9600&parity=E&unit=1] into a
// client; throws std::invalid_argument naming what to fix.
struct ControllerEndpoint {
  std::unique_ptr<hal::ModbusClient> client;
  int unit_id = 1;
};
ControllerEndpoint open_controller_endpoint(const std::string& url);

class ControllerLink {
 public:
  struct Options {
    double poll_period_s = 0.1;
    double heartbeat_period_s = 0.5;
    double retry_period_s = 1.0;
  };
  using Listener = std::function<void(const ControllerSnapshot&)>;
  // A command runs on the link thread with exclusive use of the client.
  using Command = std::function<hal::Result<void>(hal::ModbusClient&, int unit_id)>;

  ControllerLink(ControllerEndpoint endpoint, Options options);
  ~ControllerLink();
  ControllerLink(const ControllerLink&) = delete;
  ControllerLink& operator=(const ControllerLink&) = delete;

  void start(Listener listener);
  void stop();

  std::shared_ptr<const ControllerSnapshot> snapshot() const;
  // Queues a command and waits for its result (at most timeout_s; then a kTimeout error).
  hal::Result<void> execute(Command command, double timeout_s = 5.0);
  // Writes the abort command before anything queued: the emergency stop never waits behind
  // queued commands. Returns at once; the write happens within one link-loop turn.
  void urgent_abort();
  // Writes a holding register by its table name (engineering value).
  static hal::Result<void> write_named(hal::ModbusClient& c, int unit, std::string_view name, double value);

 private:
  void run();
  void poll_once();
  ControllerEndpoint ep_;
  Options opt_;
  Listener listener_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<Command, std::shared_ptr<std::promise<hal::Result<void>>>>> queue_;
  std::shared_ptr<const ControllerSnapshot> snap_;
  std::atomic<bool> running_{false}, urgent_{false};
  std::thread thread_;
  std::uint16_t heartbeat_ = 0;
  std::uint16_t last_fault_cause_ = 0;
  std::string remedy_;
  bool was_connected_ = false;
  std::uint64_t polls_ = 0, lost_links_ = 0, reconnects_ = 0;
};

}  // namespace tf::host::daemon
