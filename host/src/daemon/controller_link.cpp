#include "daemon/controller_link.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <stdexcept>
#include <unordered_map>

#include "daemon/store.hpp"
#include "tf/hal/controller_register_map.hpp"

namespace tf::host::daemon {

namespace {

double steady_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

const hal::ControllerRegister& reg(std::string_view name) {
  const auto* r = hal::find_controller_register(name);
  if (!r) throw std::logic_error("register table has no \"" + std::string(name) + "\"");
  return *r;
}

// The remedy text is read only when the fault changes; every other input register each turn.
std::uint16_t text_start() { return reg("fault_remedy_text").address; }
std::uint16_t text_end() { return static_cast<std::uint16_t>(text_start() + reg("fault_remedy_text").words); }

}  // namespace

double ControllerSnapshot::value(std::string_view name) const {
  static const std::unordered_map<std::string, const hal::ControllerRegister*> index = [] {
    std::unordered_map<std::string, const hal::ControllerRegister*> m;
    for (const auto& r : hal::controller_register_map())
      if (r.table == hal::RegisterTable::kInputRegister) m[r.name] = &r;
    return m;
  }();
  auto it = index.find(std::string(name));
  if (it == index.end()) throw std::logic_error("no input register \"" + std::string(name) + "\"");
  if (it->second->address >= inputs.size()) return 0.0;
  return hal::decode(hal::as_register_spec(*it->second), inputs[it->second->address]);
}

std::uint32_t ControllerSnapshot::cycle_count() const {
  return static_cast<std::uint32_t>(bits("cycle_count_low")) | (static_cast<std::uint32_t>(bits("cycle_count_high")) << 16);
}

ControllerEndpoint open_controller_endpoint(const std::string& url) {
  ControllerEndpoint ep;
  const std::string tcp = "modbus-tcp://", rtu = "modbus-rtu://";
  if (url.starts_with(tcp)) {
    const std::string rest = url.substr(tcp.size());
    const auto colon = rest.rfind(':');
    int port = -1;
    if (colon != std::string::npos) {
      try {
        port = std::stoi(rest.substr(colon + 1));
      } catch (...) {
      }
    }
    if (colon == std::string::npos || colon == 0 || port <= 0 || port > 65535)
      throw std::invalid_argument("--controller " + url + ": expected modbus-tcp://HOST:PORT, e.g. modbus-tcp://127.0.0.1:1502");
    ep.client = std::make_unique<hal::ModbusTcpClient>(hal::ModbusTcpConfig{rest.substr(0, colon), port});
    return ep;
  }
  if (url.starts_with(rtu)) {
    std::string rest = url.substr(rtu.size());
    hal::ModbusRtuConfig cfg;
    const auto q = rest.find('?');
    std::string query = q == std::string::npos ? "" : rest.substr(q + 1);
    cfg.device = rest.substr(0, q);
    if (cfg.device.empty() || cfg.device[0] != '/')
      throw std::invalid_argument("--controller " + url + ": expected modbus-rtu:///dev/ttyUSB0[?baud=9600&parity=E&unit=1]");
    while (!query.empty()) {
      const auto amp = query.find('&');
      const std::string kv = query.substr(0, amp);
      query = amp == std::string::npos ? "" : query.substr(amp + 1);
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
      try {
        if (k == "baud") cfg.baud = std::stoi(v);
        else if (k == "parity" && v.size() == 1 && (v == "N" || v == "E" || v == "O")) cfg.parity = v[0];
        else if (k == "unit") ep.unit_id = std::stoi(v);
        else if (k == "stop_bits") cfg.stop_bits = std::stoi(v);
        else throw std::invalid_argument(k);
      } catch (...) {
        throw std::invalid_argument("--controller " + url + ": bad option \"" + kv +
                                    "\" (known: baud=N, parity=N|E|O, stop_bits=1|2, unit=1..247)");
      }
    }
    ep.client = std::make_unique<hal::ModbusRtuClient>(cfg);
    return ep;
  }
  throw std::invalid_argument("--controller " + url + ": expected modbus-tcp://HOST:PORT or modbus-rtu:///dev/ttyX");
}

ControllerLink::ControllerLink(ControllerEndpoint endpoint, Options options) : ep_(std::move(endpoint)), opt_(options) {
  auto s = std::make_shared<ControllerSnapshot>();
  s->link = ep_.client->describe();
  s->last_error = "connecting";
  snap_ = s;
}

ControllerLink::~ControllerLink() { stop(); }

void ControllerLink::start(Listener listener) {
  listener_ = std::move(listener);
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

void ControllerLink::stop() {
  if (!running_.exchange(false)) return;
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  std::lock_guard lk(mu_);
  for (auto& [cmd, p] : queue_) p->set_value(hal::make_error(hal::HalError::Code::kDisconnected, "daemon stopping"));
  queue_.clear();
}

std::shared_ptr<const ControllerSnapshot> ControllerLink::snapshot() const {
  std::lock_guard lk(mu_);
  return snap_;
}

hal::Result<void> ControllerLink::execute(Command command, double timeout_s) {
  auto p = std::make_shared<std::promise<hal::Result<void>>>();
  auto f = p->get_future();
  {
    std::lock_guard lk(mu_);
    queue_.emplace_back(std::move(command), p);
  }
  cv_.notify_all();
  if (f.wait_for(std::chrono::duration<double>(timeout_s)) != std::future_status::ready)
    return hal::make_error(hal::HalError::Code::kTimeout, "the controller link did not run the command within " +
                                                              std::to_string(static_cast<int>(timeout_s)) + " s");
  return f.get();
}

void ControllerLink::urgent_abort() {
  urgent_ = true;
  cv_.notify_all();
}

hal::Result<void> ControllerLink::write_named(hal::ModbusClient& c, int unit, std::string_view name, double value) {
  const auto& r = reg(name);
  auto raw = hal::encode(hal::as_register_spec(r), value);
  if (!raw) return raw.error();
  return c.write_register(unit, r.address, *raw, r.name);
}

void ControllerLink::run() {
  double next_poll = 0, next_heartbeat = 0;
  while (running_) {
    if (urgent_.exchange(false)) {
      auto r = write_named(*ep_.client, ep_.unit_id, "command", 2);
      if (!r) spdlog::error("emergency stop: abort write failed: {}", r.error().message);
      else spdlog::warn("emergency stop: abort written to the controller");
    }
    std::pair<Command, std::shared_ptr<std::promise<hal::Result<void>>>> item;
    bool have = false;
    {
      std::lock_guard lk(mu_);
      if (!queue_.empty()) {
        item = std::move(queue_.front());
        queue_.pop_front();
        have = true;
      }
    }
    if (have) {
      item.second->set_value(item.first(*ep_.client, ep_.unit_id));
      continue;  // commands first, then the poll (an urgent abort is checked between them)
    }
    const double now = steady_now();
    if (now >= next_heartbeat && was_connected_) {
      auto r = write_named(*ep_.client, ep_.unit_id, "heartbeat", ++heartbeat_);
      if (!r) spdlog::debug("heartbeat: {}", r.error().message);
      next_heartbeat = now + opt_.heartbeat_period_s;
    }
    if (now >= next_poll) {
      poll_once();
      next_poll = now + (was_connected_ ? opt_.poll_period_s : opt_.retry_period_s);
      if (listener_) listener_(*snapshot());
    }
    std::unique_lock lk(mu_);
    const double wait = std::max(0.0, std::min(next_poll, was_connected_ ? next_heartbeat : next_poll) - steady_now());
    cv_.wait_for(lk, std::chrono::duration<double>(wait), [this] { return !running_ || urgent_ || !queue_.empty(); });
  }
}

void ControllerLink::poll_once() {
  auto s = std::make_shared<ControllerSnapshot>();
  s->link = ep_.client->describe();
  s->inputs.assign(hal::controller_table_size(hal::RegisterTable::kInputRegister), 0);
  s->steady_s = steady_now();
  s->epoch_s = now_epoch_s();
  // At most 125 registers per read (Modbus limit).
  hal::Result<void> r;
  auto read_range = [&](std::uint16_t from, std::uint16_t to) {
    for (std::uint16_t a = from; a < to && r.ok(); a += 125) {
      const std::uint16_t n = static_cast<std::uint16_t>(std::min<int>(125, to - a));
      r = ep_.client->read_input_registers(ep_.unit_id, a, std::span(s->inputs).subspan(a, n), "controller status");
    }
  };
  read_range(0, text_start());
  read_range(text_end(), static_cast<std::uint16_t>(s->inputs.size()));
  if (r.ok() && s->value("protocol_version") != hal::kControllerProtocolVersion)
    r = hal::make_error(hal::HalError::Code::kBadResponse,
                        "the controller speaks register map version " + std::to_string(s->bits("protocol_version")) +
                            ", this daemon version " + std::to_string(hal::kControllerProtocolVersion) +
                            ": update the daemon or the controller so they match");
  if (r.ok()) {
    const auto cause = static_cast<std::uint16_t>(s->bits("fault_cause"));
    if (cause != last_fault_cause_ || (cause != 0 && remedy_.empty())) {
      const auto& t = reg("fault_remedy_text");
      std::vector<std::uint16_t> words(t.words);
      auto tr = ep_.client->read_input_registers(ep_.unit_id, t.address, words, "fault remedy text");
      if (tr.ok()) {
        remedy_.clear();
        for (auto w : words)
          for (char ch : {static_cast<char>(w >> 8), static_cast<char>(w & 0xff)})
            if (ch != 0) remedy_ += ch;
        last_fault_cause_ = cause;
      }
    }
    if (cause == 0) remedy_.clear();
    s->fault_remedy_text = remedy_;
  }
  std::lock_guard lk(mu_);
  ++polls_;
  if (r.ok()) {
    if (!was_connected_ && polls_ > 1) {
      ++reconnects_;
      spdlog::info("controller link up: {}", s->link);
    }
    was_connected_ = true;
    s->connected = true;
  } else {
    if (was_connected_) {
      ++lost_links_;
      spdlog::warn("controller link lost: {}", r.error().message);
    }
    was_connected_ = false;
    s->connected = false;
    s->last_error = r.error().message;
    s->inputs = snap_->inputs;  // keep the last values visible, marked as not connected
    s->fault_remedy_text = snap_->fault_remedy_text;
  }
  s->polls = polls_;
  s->lost_links = lost_links_;
  s->reconnects = reconnects_;
  snap_ = s;
}

}  // namespace tf::host::daemon
