// The mock devices' Modbus servers: libmodbus on loopback TCP (one thread per connection, so a
// hostile client only ever stalls itself) and on the server end of a socat pty pair for RTU
// (one thread; frames delimited by their function code's length and the inter-frame gap, so
// several unit ids share the bus as on RS-485).
#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <spdlog/spdlog.h>

#include "tf/hil/error.hpp"
#include "tf/hil/mock_devices.hpp"

extern char** environ;

namespace tf::hil {
namespace {

constexpr int kMaxTcpClients = 32;
constexpr int kPollMs = 50;            // how often idle threads look at the stop flag
constexpr int kRtuGapMs = 20;          // a pause this long ends (and discards) a partial RTU frame
constexpr int kTcpByteTimeoutUs = 100000;  // a TCP frame must complete within 100 ms per byte gap

std::uint16_t crc16_modbus(const std::uint8_t* p, std::size_t n) {
  std::uint16_t crc = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0xA001) : static_cast<std::uint16_t>(crc >> 1);
  }
  return crc;
}

struct Request {
  int unit = 0;
  int function = 0;
  hal::RegisterTable table = hal::RegisterTable::kHoldingRegister;
  std::uint16_t address = 0;
  int count = 0;
  bool write = false;
  bool known = false;
};

Request parse(const std::uint8_t* req, int length, int offset) {
  Request r;
  r.unit = req[offset - 1];
  r.function = req[offset];
  if (length < offset + 5) return r;
  r.address = static_cast<std::uint16_t>((req[offset + 1] << 8) | req[offset + 2]);
  const int n = (req[offset + 3] << 8) | req[offset + 4];
  r.known = true;
  switch (r.function) {
    case MODBUS_FC_READ_COILS: r.table = hal::RegisterTable::kCoil; r.count = n; break;
    case MODBUS_FC_READ_DISCRETE_INPUTS: r.table = hal::RegisterTable::kDiscreteInput; r.count = n; break;
    case MODBUS_FC_READ_HOLDING_REGISTERS: r.table = hal::RegisterTable::kHoldingRegister; r.count = n; break;
    case MODBUS_FC_READ_INPUT_REGISTERS: r.table = hal::RegisterTable::kInputRegister; r.count = n; break;
    case MODBUS_FC_WRITE_SINGLE_COIL: r.table = hal::RegisterTable::kCoil; r.count = 1; r.write = true; break;
    case MODBUS_FC_WRITE_SINGLE_REGISTER: r.table = hal::RegisterTable::kHoldingRegister; r.count = 1; r.write = true; break;
    case MODBUS_FC_WRITE_MULTIPLE_COILS: r.table = hal::RegisterTable::kCoil; r.count = n; r.write = true; break;
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: r.table = hal::RegisterTable::kHoldingRegister; r.count = n; r.write = true; break;
    default: r.known = false;
  }
  return r;
}

// A response of the right length whose check fails: a wrong CRC (RTU) or a wrong transaction
// id (TCP). Its payload bytes are 0xA5.
std::vector<std::uint8_t> garbage_reply(const std::uint8_t* req, const Request& r, bool rtu) {
  std::vector<std::uint8_t> body{static_cast<std::uint8_t>(r.unit), static_cast<std::uint8_t>(r.function)};
  if (r.function <= MODBUS_FC_READ_INPUT_REGISTERS) {
    const int bytes = r.function <= MODBUS_FC_READ_DISCRETE_INPUTS ? (r.count + 7) / 8 : 2 * r.count;
    body.push_back(static_cast<std::uint8_t>(bytes));
    body.insert(body.end(), static_cast<std::size_t>(bytes), 0xA5);
  } else {
    body.insert(body.end(), 4, 0xA5);
  }
  std::vector<std::uint8_t> out;
  if (rtu) {
    out = body;
    const std::uint16_t crc = static_cast<std::uint16_t>(crc16_modbus(body.data(), body.size()) ^ 0x5A5A);
    out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
    out.push_back(static_cast<std::uint8_t>(crc >> 8));
  } else {
    const std::uint16_t tid = static_cast<std::uint16_t>(((req[0] << 8) | req[1]) + 1);
    const std::size_t len = body.size();
    out = {static_cast<std::uint8_t>(tid >> 8), static_cast<std::uint8_t>(tid & 0xFF), 0, 0,
           static_cast<std::uint8_t>(len >> 8), static_cast<std::uint8_t>(len & 0xFF)};
    out.insert(out.end(), body.begin(), body.end());
  }
  return out;
}

void write_all(int fd, const std::vector<std::uint8_t>& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w <= 0) return;
    done += static_cast<std::size_t>(w);
  }
}

// Length of the RTU request in buf (function code rules), 0 when more bytes are needed,
// -1 when the function is one we cannot size.
int rtu_request_length(const std::uint8_t* buf, int n) {
  if (n < 2) return 0;
  switch (buf[1]) {
    case 1: case 2: case 3: case 4: case 5: case 6: return 8;
    case 15: case 16: return n < 7 ? 0 : 9 + buf[6];
    default: return -1;
  }
}

}  // namespace

std::unique_ptr<MockModbusBus> MockModbusBus::tcp(const std::string& host, int port, std::vector<MockDevice*> devices,
                                                  Shared shared) {
  std::unique_ptr<MockModbusBus> bus(new MockModbusBus());
  bus->devices_ = std::move(devices);
  bus->shared_ = shared;
  bus->host_ = host;
  in_addr parsed{};
  if (inet_pton(AF_INET, host.c_str(), &parsed) != 1) {
    throw HilError("mock Modbus TCP server: \"" + host + "\" is not an IPv4 address (e.g. 127.0.0.1)");
  }
  if (port < 0 || port > 65535) throw HilError("mock Modbus TCP server: port " + std::to_string(port) + " is not 0-65535");
  modbus_t* ctx = modbus_new_tcp(host.c_str(), port);
  if (ctx == nullptr) throw HilError("mock Modbus TCP server: bad address " + host + ":" + std::to_string(port));
  bus->listen_fd_ = modbus_tcp_listen(ctx, 16);
  const int err = errno;
  modbus_free(ctx);
  if (bus->listen_fd_ < 0) {
    throw HilError("mock Modbus TCP server: cannot listen on " + host + ":" + std::to_string(port) + ": " +
                   modbus_strerror(err) + " (pick another --modbus-tcp port)");
  }
  sockaddr_in addr{};
  socklen_t len = sizeof addr;
  getsockname(bus->listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  bus->port_ = ntohs(addr.sin_port);
  bus->accept_thread_ = std::thread([b = bus.get()] { b->tcp_accept_loop(); });
  return bus;
}

std::unique_ptr<MockModbusBus> MockModbusBus::rtu(const std::filesystem::path& client_link, int baud, char parity,
                                                  int stop_bits, std::vector<MockDevice*> devices, Shared shared) {
  std::unique_ptr<MockModbusBus> bus(new MockModbusBus());
  bus->devices_ = std::move(devices);
  bus->shared_ = shared;
  bus->client_path_ = client_link;
  bus->server_path_ = client_link.string() + ".hil";
  std::error_code ec;
  std::filesystem::remove(bus->client_path_, ec);
  std::filesystem::remove(bus->server_path_, ec);
  const std::string a = "pty,raw,echo=0,link=" + bus->server_path_.string();
  const std::string b = "pty,raw,echo=0,link=" + bus->client_path_.string();
  std::vector<char*> argv{const_cast<char*>("socat"), const_cast<char*>(a.c_str()), const_cast<char*>(b.c_str()),
                          nullptr};
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, "socat", nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    throw HilError(std::string("mock Modbus RTU: cannot start socat (") + std::strerror(rc) +
                   "): install it with `apt-get install socat`");
  }
  bus->socat_pid_ = pid;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!(std::filesystem::exists(bus->server_path_, ec) && std::filesystem::exists(bus->client_path_, ec))) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      bus->socat_pid_ = -1;
      throw HilError("mock Modbus RTU: socat exited before creating " + bus->client_path_.string() +
                     " (is the directory writable?)");
    }
    if (std::chrono::steady_clock::now() > deadline) {
      throw HilError("mock Modbus RTU: socat did not create " + bus->client_path_.string() + " within 5 s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  modbus_t* ctx = modbus_new_rtu(bus->server_path_.c_str(), baud, parity, 8, stop_bits);
  if (ctx == nullptr || modbus_connect(ctx) != 0) {
    const std::string why = modbus_strerror(errno);
    if (ctx) modbus_free(ctx);
    throw HilError("mock Modbus RTU: cannot open " + bus->server_path_.string() + ": " + why);
  }
  bus->rtu_ctx_ = ctx;
  bus->rtu_thread_ = std::thread([b = bus.get()] { b->rtu_loop(); });
  return bus;
}

MockModbusBus::~MockModbusBus() { stop(); }

void MockModbusBus::stop() {
  stop_ = true;
  if (accept_thread_.joinable()) accept_thread_.join();
  {
    std::lock_guard lock(clients_mutex_);
    for (auto& t : client_threads_)
      if (t.joinable()) t.join();
    client_threads_.clear();
  }
  if (listen_fd_ >= 0) ::close(listen_fd_);
  listen_fd_ = -1;
  if (rtu_thread_.joinable()) rtu_thread_.join();
  if (rtu_ctx_ != nullptr) {
    modbus_close(static_cast<modbus_t*>(rtu_ctx_));
    modbus_free(static_cast<modbus_t*>(rtu_ctx_));
    rtu_ctx_ = nullptr;
  }
  if (socat_pid_ > 0) {
    kill(socat_pid_, SIGTERM);
    int status = 0;
    waitpid(socat_pid_, &status, 0);
    socat_pid_ = -1;
    std::error_code ec;
    std::filesystem::remove(client_path_, ec);
    std::filesystem::remove(server_path_, ec);
  }
}

bool MockModbusBus::handle(void* vctx, const std::uint8_t* req, int length, bool rtu) {
  auto* ctx = static_cast<modbus_t*>(vctx);
  const int offset = rtu ? 1 : 7;
  if (length < offset + 1) return true;
  const Request r = parse(req, length, offset);
  std::unique_lock lock(*shared_.machine_mutex);
  MockDevice* dev = nullptr;
  for (auto* d : devices_)
    if (d->unit_id() == r.unit) dev = d;
  if (dev == nullptr) {
    // On RS-485 nobody answers an absent unit; a TCP gateway says so.
    if (!rtu) modbus_reply_exception(ctx, req, MODBUS_EXCEPTION_GATEWAY_TARGET);
    return true;
  }
  const CommFault fault = shared_.faults ? shared_.faults->comm_fault(dev->name()) : CommFault::kNone;
  if (fault == CommFault::kSilent) return true;
  if (fault == CommFault::kSlow) {
    const double delay = shared_.faults->slow_reply_delay_s;
    lock.unlock();
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(delay);
    while (!stop_ && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    lock.lock();
    if (stop_) return false;
  }
  if (fault == CommFault::kGarbage) {
    write_all(modbus_get_socket(ctx), garbage_reply(req, r, rtu));
    return true;
  }
  if (!r.known) {
    modbus_reply_exception(ctx, req, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
    return true;
  }
  if (shared_.plant) dev->refresh(*shared_.plant);
  if (auto ex = dev->check(r.function, r.table, r.address, r.count, r.write)) {
    modbus_reply_exception(ctx, req, static_cast<unsigned>(*ex));
    return true;
  }
  const int rc = modbus_reply(ctx, req, length, dev->bank().mapping());
  if (r.write) {
    dev->on_write(r.table, r.address, r.count);
    if (shared_.plant) dev->refresh(*shared_.plant);
  }
  ++served_;
  return rc >= 0;
}

void MockModbusBus::tcp_accept_loop() {
  std::atomic<int> active{0};
  while (!stop_) {
    pollfd p{listen_fd_, POLLIN, 0};
    if (poll(&p, 1, kPollMs) <= 0) continue;
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) continue;
    std::lock_guard lock(clients_mutex_);
    if (active.load() >= kMaxTcpClients) {
      ::close(fd);
      continue;
    }
    // A client that stops reading must not block a reply (and the machine mutex) for long.
    timeval tv{0, 200000};
    setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    ++active;
    client_threads_.emplace_back([this, fd, &active] {
      tcp_client_loop(fd);
      --active;
    });
  }
  // Client threads reference `active`: join them before it goes out of scope.
  std::lock_guard lock(clients_mutex_);
  for (auto& t : client_threads_)
    if (t.joinable()) t.join();
  client_threads_.clear();
}

void MockModbusBus::tcp_client_loop(int fd) {
  modbus_t* ctx = modbus_new_tcp(host_.c_str(), port_);
  if (ctx == nullptr) {
    ::close(fd);
    return;
  }
  modbus_set_socket(ctx, fd);
  modbus_set_indication_timeout(ctx, 1, 0);
  modbus_set_byte_timeout(ctx, 0, kTcpByteTimeoutUs);
  std::uint8_t req[MODBUS_TCP_MAX_ADU_LENGTH];
  while (!stop_) {
    pollfd p{fd, POLLIN, 0};
    const int pr = poll(&p, 1, kPollMs);
    if (pr < 0) break;
    if (pr == 0) continue;
    const int rc = modbus_receive(ctx, req);
    if (rc < 0) break;  // closed, a partial frame that timed out, or a frame we cannot parse
    if (rc == 0) continue;
    if (!handle(ctx, req, rc, false)) break;
  }
  ::close(fd);
  modbus_free(ctx);
}

void MockModbusBus::rtu_loop() {
  auto* ctx = static_cast<modbus_t*>(rtu_ctx_);
  const int fd = modbus_get_socket(ctx);
  std::uint8_t buf[MODBUS_RTU_MAX_ADU_LENGTH];
  int n = 0;
  while (!stop_) {
    pollfd p{fd, POLLIN, 0};
    const int pr = poll(&p, 1, n > 0 ? kRtuGapMs : kPollMs);
    if (pr < 0) break;
    if (pr == 0) {
      // Silence: whatever is buffered is a complete frame of an unknown function or garbage.
      if (n >= 4 && crc16_modbus(buf, static_cast<std::size_t>(n - 2)) == (buf[n - 2] | (buf[n - 1] << 8))) {
        handle(ctx, buf, n, true);
      }
      n = 0;
      continue;
    }
    const ssize_t r = ::read(fd, buf + n, sizeof buf - static_cast<std::size_t>(n));
    if (r <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kPollMs));
      continue;
    }
    n += static_cast<int>(r);
    for (;;) {
      const int len = rtu_request_length(buf, n);
      if (len <= 0 || len > static_cast<int>(sizeof buf)) {
        if (len > static_cast<int>(sizeof buf) || n == static_cast<int>(sizeof buf)) n = 0;
        break;
      }
      if (n < len) break;
      const std::uint16_t crc = crc16_modbus(buf, static_cast<std::size_t>(len - 2));
      if (crc == (buf[len - 2] | (buf[len - 1] << 8))) {
        handle(ctx, buf, len, true);
        std::memmove(buf, buf + len, static_cast<std::size_t>(n - len));
        n -= len;
      } else {
        n = 0;  // out of step: drop everything and resynchronise on the next silence
        break;
      }
    }
  }
}

}  // namespace tf::hil
