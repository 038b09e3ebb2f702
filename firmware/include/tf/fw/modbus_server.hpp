#pragma once
// The Modbus server the controller serves to the host (libmodbus), in its own threads:
// TCP (one thread per client, at most max_clients; when full, a new connection closes the
// least recently active one) or RTU (one thread on the serial line).
// Every request is checked against the controller register table before libmodbus answers:
// writes outside the table, to read-only registers or out of range get an exception and
// change nothing; an FC 16 write is applied only if all of it is valid; start is refused
// unless the controller is Ready with a valid staged recipe. The control tick never waits
// on it: the exchange is the HostMailbox.
#include <atomic>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "tf/fw/firmware_config.hpp"
#include "tf/fw/host_mailbox.hpp"

namespace tf::fw {

struct ModbusServerOptions {
  double byte_timeout_s = 0.5;   // a partial frame is dropped after this gap
  double idle_timeout_s = 60.0;  // a TCP client silent this long is disconnected
  int max_clients = 8;
  int unit_id = 1;               // RTU: the controller's address (TCP ignores the unit id)
  int rtu_baud = 19200;
  char rtu_parity = 'E';
  int rtu_stop_bits = 1;
};

struct ModbusServerStats {
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> exceptions{0};
  std::atomic<std::uint64_t> dropped_frames{0};  // receive errors (bad/partial frames)
  std::atomic<std::uint64_t> clients{0};          // accepted so far
  std::atomic<std::uint64_t> evicted{0};          // closed to make room (least recently active)
};

class ControllerModbusServer {
 public:
  // Throws FwError naming the address / device and the reason.
  static std::unique_ptr<ControllerModbusServer> start_tcp(HostMailbox& mailbox, const FirmwareConfig& cfg,
                                                          const std::string& host, int port,
                                                          ModbusServerOptions options = {});
  static std::unique_ptr<ControllerModbusServer> start_rtu(HostMailbox& mailbox, const FirmwareConfig& cfg,
                                                          const std::string& device, ModbusServerOptions options = {});
  ~ControllerModbusServer();
  void stop();
  int port() const { return port_; }  // TCP: the bound port (useful with port 0)
  const ModbusServerStats& stats() const { return stats_; }

 private:
  ControllerModbusServer(HostMailbox& mailbox, const FirmwareConfig& cfg, ModbusServerOptions options);
  struct Client {
    std::thread thread;
    int fd = -1;
    std::atomic<bool> done{false};
    std::atomic<bool> evicted{false};
    std::atomic<std::int64_t> last_active_ns{0};  // steady clock, last request received
  };
  void accept_loop();
  void client_loop(Client* client);
  void rtu_loop();

  HostMailbox& mailbox_;
  FirmwareConfig cfg_;
  ModbusServerOptions options_;
  ModbusServerStats stats_;
  std::atomic<bool> stop_{false};
  int listen_fd_ = -1;
  int port_ = 0;
  std::string host_;
  void* rtu_ctx_ = nullptr;  // modbus_t*
  std::thread main_thread_;
  std::mutex clients_m_;
  std::list<Client> clients_;
};

// Starts the server a program's flags name: tcp "HOST:PORT" (port 0: any free port) or an RTU
// serial device (at most one of them; nullptr when both are empty). Throws FwError naming the
// flag. Prints where it serves on stderr, prefixed with `program`.
std::unique_ptr<ControllerModbusServer> start_host_server(HostMailbox& mailbox, const FirmwareConfig& cfg,
                                                          const std::string& tcp, const std::string& rtu,
                                                          const ModbusServerOptions& options, const std::string& program);

// Handles one received request on ctx (a modbus_t*): checks, applies, replies. Exposed for
// tests that feed frames directly. Returns false if an exception was sent.
bool handle_modbus_request(void* ctx, const std::uint8_t* req, int len, HostMailbox& mailbox,
                           const FirmwareConfig& cfg, ModbusServerStats& stats);

}  // namespace tf::fw
