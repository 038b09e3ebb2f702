#pragma once
// A real libmodbus server for the hal tests: loopback TCP on an ephemeral port, or RTU on one
// end of a socat pty pair. It stands for the field device (hardware), never for the code
// under test. Modes let a test make it stop answering or answer garbage; a filter can answer
// a request with an exception (an E5CC that refuses writes before "communications writing").
#include <arpa/inet.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace tf::hal::test {

class TestModbusServer {
 public:
  enum class Mode { kNormal, kSilent, kGarbage };
  struct Request {
    int unit = 0;
    int function = 0;
    std::uint16_t address = 0;
    std::uint16_t value = 0;  // FC 05/06: the value written; reads: the count
  };
  // Returns 0 to answer normally, or a Modbus exception code to answer with.
  using Filter = std::function<int(const Request&)>;

  static constexpr int kCoils = 0x100, kDiscrete = 0x100, kHolding = 0x2200, kInput = 0x0400;

  // port 0: an ephemeral port (read it with port()).
  static std::unique_ptr<TestModbusServer> tcp(int port = 0) {
    std::unique_ptr<TestModbusServer> s(new TestModbusServer());
    s->ctx_ = modbus_new_tcp("127.0.0.1", port);
    s->listen_fd_ = modbus_tcp_listen(s->ctx_, 8);
    if (s->listen_fd_ < 0) return nullptr;
    sockaddr_in addr{};
    socklen_t len = sizeof addr;
    getsockname(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    s->port_ = ntohs(addr.sin_port);
    modbus_set_indication_timeout(s->ctx_, 0, 500000);  // a partial frame must not stall the server
    s->thread_ = std::thread([p = s.get()] { p->serve_tcp(); });
    return s;
  }

  static std::unique_ptr<TestModbusServer> rtu(const std::string& device, int unit) {
    std::unique_ptr<TestModbusServer> s(new TestModbusServer());
    s->ctx_ = modbus_new_rtu(device.c_str(), 115200, 'N', 8, 1);
    if (!s->ctx_) return nullptr;
    modbus_set_slave(s->ctx_, unit);
    if (modbus_connect(s->ctx_) != 0) return nullptr;
    modbus_set_indication_timeout(s->ctx_, 0, 100000);
    s->rtu_ = true;
    s->thread_ = std::thread([p = s.get()] { p->serve_rtu(); });
    return s;
  }

  ~TestModbusServer() { stop(); }

  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int c : clients_) ::close(c);
    clients_.clear();
    if (listen_fd_ >= 0) ::close(listen_fd_);
    listen_fd_ = -1;
    if (ctx_) {
      if (rtu_) modbus_close(ctx_);
      modbus_free(ctx_);
      ctx_ = nullptr;
    }
    if (map_) modbus_mapping_free(map_);
    map_ = nullptr;
  }

  int port() const { return port_; }
  void set_mode(Mode m) { mode_ = m; }
  void set_filter(Filter f) {
    std::lock_guard<std::mutex> l(mu_);
    filter_ = std::move(f);
  }

  void set_holding(std::uint16_t a, std::uint16_t v) { with([&] { map_->tab_registers[a] = v; }); }
  void set_input(std::uint16_t a, std::uint16_t v) { with([&] { map_->tab_input_registers[a] = v; }); }
  void set_coil(std::uint16_t a, bool v) { with([&] { map_->tab_bits[a] = v ? 1 : 0; }); }
  void set_discrete(std::uint16_t a, bool v) { with([&] { map_->tab_input_bits[a] = v ? 1 : 0; }); }
  std::uint16_t holding(std::uint16_t a) { std::uint16_t v = 0; with([&] { v = map_->tab_registers[a]; }); return v; }
  bool coil(std::uint16_t a) { bool v = false; with([&] { v = map_->tab_bits[a] != 0; }); return v; }
  std::vector<Request> requests() { std::vector<Request> r; with([&] { r = log_; }); return r; }
  void clear_requests() { with([&] { log_.clear(); }); }

 private:
  TestModbusServer() { map_ = modbus_mapping_new(kCoils, kDiscrete, kHolding, kInput); }

  template <typename F>
  void with(F f) {
    std::lock_guard<std::mutex> l(mu_);
    f();
  }

  void handle(const std::uint8_t* q, int len, int fd) {
    const int hl = modbus_get_header_length(ctx_);
    Request r;
    r.unit = q[hl - 1];
    r.function = q[hl];
    if (len >= hl + 5) {
      r.address = static_cast<std::uint16_t>(q[hl + 1] << 8 | q[hl + 2]);
      r.value = static_cast<std::uint16_t>(q[hl + 3] << 8 | q[hl + 4]);
    }
    std::lock_guard<std::mutex> l(mu_);
    log_.push_back(r);
    if (mode_ == Mode::kSilent) return;
    if (mode_ == Mode::kGarbage) {
      // A response of the right length whose byte count / CRC is wrong.
      std::vector<std::uint8_t> g;
      if (!rtu_) g = {q[0], q[1], 0, 0, 0, 5, q[6], q[7], 2, 0xAB, 0xCD};
      else {
        g = {q[0], q[1], static_cast<std::uint8_t>(2 * r.value)};
        for (int i = 0; i < 2 * r.value; ++i) g.push_back(0x55);
        g.push_back(0x00);
        g.push_back(0x00);
      }
      (void)!::write(fd, g.data(), g.size());
      return;
    }
    if (filter_) {
      if (int ex = filter_(r); ex != 0) {
        modbus_reply_exception(ctx_, q, static_cast<unsigned>(ex));
        return;
      }
    }
    modbus_reply(ctx_, q, len, map_);
  }

  void serve_tcp() {
    std::uint8_t q[MODBUS_TCP_MAX_ADU_LENGTH];
    while (!stop_) {
      fd_set rd;
      FD_ZERO(&rd);
      FD_SET(listen_fd_, &rd);
      int maxfd = listen_fd_;
      for (int c : clients_) {
        FD_SET(c, &rd);
        maxfd = std::max(maxfd, c);
      }
      timeval tv{0, 20000};
      if (select(maxfd + 1, &rd, nullptr, nullptr, &tv) <= 0) continue;
      if (FD_ISSET(listen_fd_, &rd)) {
        int c = ::accept(listen_fd_, nullptr, nullptr);
        if (c >= 0) clients_.push_back(c);
      }
      for (std::size_t i = 0; i < clients_.size();) {
        const int c = clients_[i];
        if (FD_ISSET(c, &rd)) {
          modbus_set_socket(ctx_, c);
          const int rc = modbus_receive(ctx_, q);
          if (rc > 0) handle(q, rc, c);
          else if (rc < 0) {
            ::close(c);
            clients_.erase(clients_.begin() + static_cast<long>(i));
            continue;
          }
        }
        ++i;
      }
    }
  }

  void serve_rtu() {
    std::uint8_t q[MODBUS_RTU_MAX_ADU_LENGTH];
    while (!stop_) {
      const int rc = modbus_receive(ctx_, q);
      if (rc > 0) handle(q, rc, modbus_get_socket(ctx_));
      else if (rc < 0 && errno != ETIMEDOUT) modbus_flush(ctx_);
    }
  }

  modbus_t* ctx_ = nullptr;
  modbus_mapping_t* map_ = nullptr;
  int listen_fd_ = -1;
  int port_ = 0;
  bool rtu_ = false;
  std::vector<int> clients_;
  std::atomic<bool> stop_{false};
  std::atomic<Mode> mode_{Mode::kNormal};
  std::mutex mu_;
  Filter filter_;
  std::vector<Request> log_;
  std::thread thread_;
};

// A socat pty pair (two linked pseudo-terminals), for real RTU framing without hardware.
class SocatPair {
 public:
  static bool available() { return std::filesystem::exists("/usr/bin/socat") || std::filesystem::exists("/bin/socat"); }

  explicit SocatPair(const std::filesystem::path& dir) : a_(dir / "ttyA"), b_(dir / "ttyB") {
    const std::string arg_a = "pty,raw,echo=0,link=" + a_.string();
    const std::string arg_b = "pty,raw,echo=0,link=" + b_.string();
    const char* argv[] = {"socat", arg_a.c_str(), arg_b.c_str(), nullptr};
    if (posix_spawnp(&pid_, "socat", nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0) pid_ = -1;
    for (int i = 0; i < 300 && pid_ > 0; ++i) {
      if (std::filesystem::exists(a_) && std::filesystem::exists(b_)) {
        ok_ = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~SocatPair() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool ok() const { return ok_; }
  std::string a() const { return a_.string(); }
  std::string b() const { return b_.string(); }

 private:
  std::filesystem::path a_, b_;
  pid_t pid_ = -1;
  bool ok_ = false;
};

// A fresh temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "tf_hal_XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// A TCP port that nothing listens on (bound, read, released).
inline int unused_tcp_port() {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

}  // namespace tf::hal::test
