#pragma once
// Modbus master (client) over TCP or RTU (RS-485), on libmodbus 3.1.
//
// THREAD-SAFETY: a client is NOT thread-safe. One client per bus, owned and used by one
// poller thread (the firmware's I/O layer); several devices on one RTU bus share that one
// client and pass their unit id per call.
//
// Every call returns a Result: timeouts, broken links, exception responses and garbage are
// errors whose message names what was being read ("E5CC zone1 unit 1 PV (0x2000): timeout
// after 200 ms") plus libmodbus's errno text. Timeouts and broken links are retried
// (`retries` times, reconnecting first when the link broke); exception responses are not
// retried (the device answered: asking again gives the same answer).
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "tf/hal/result.hpp"

namespace tf::hal {

struct ModbusTiming {
  double response_timeout_s = 0.2;  // from the end of the request to the first response byte
  double byte_timeout_s = 0.05;     // between two bytes of one response
  int retries = 2;                  // extra attempts after a timeout or broken link
};

struct ModbusTcpConfig {
  std::string host = "127.0.0.1";
  int port = 502;
};

struct ModbusRtuConfig {
  std::string device;  // "/dev/ttyUSB0" (a USB identity is resolved to this before)
  int baud = 9600;
  char parity = 'E';  // 'N', 'E' or 'O'
  int data_bits = 8;
  int stop_bits = 1;
};

// Request counters, for diagnostics and tests.
struct ModbusStats {
  std::uint64_t requests = 0;    // calls made by the user
  std::uint64_t failures = 0;    // calls that returned an error
  std::uint64_t retries = 0;     // extra attempts
  std::uint64_t reconnects = 0;  // successful (re)connections after the first
};

class ModbusClient {
 public:
  virtual ~ModbusClient() = default;

  // `what` names the item for error messages ("E5CC zone1 PV"); the unit id and address are
  // appended by the client. out.size() registers / bits are read starting at `address`.
  virtual Result<void> read_holding_registers(int unit_id, std::uint16_t address, std::span<std::uint16_t> out,
                                              std::string_view what = {}) = 0;
  virtual Result<void> read_input_registers(int unit_id, std::uint16_t address, std::span<std::uint16_t> out,
                                            std::string_view what = {}) = 0;
  virtual Result<void> read_coils(int unit_id, std::uint16_t address, std::span<std::uint8_t> out,
                                  std::string_view what = {}) = 0;
  virtual Result<void> read_discrete_inputs(int unit_id, std::uint16_t address, std::span<std::uint8_t> out,
                                            std::string_view what = {}) = 0;
  virtual Result<void> write_register(int unit_id, std::uint16_t address, std::uint16_t value,
                                      std::string_view what = {}) = 0;  // FC 06
  virtual Result<void> write_registers(int unit_id, std::uint16_t address, std::span<const std::uint16_t> values,
                                       std::string_view what = {}) = 0;  // FC 16
  virtual Result<void> write_coil(int unit_id, std::uint16_t address, bool on, std::string_view what = {}) = 0;  // FC 05

  // One-value conveniences built on the calls above.
  Result<std::uint16_t> read_holding_register(int unit_id, std::uint16_t address, std::string_view what = {});
  Result<std::uint16_t> read_input_register(int unit_id, std::uint16_t address, std::string_view what = {});
  Result<bool> read_coil(int unit_id, std::uint16_t address, std::string_view what = {});
  Result<bool> read_discrete_input(int unit_id, std::uint16_t address, std::string_view what = {});

  // A human-readable name of the bus ("tcp 127.0.0.1:1502", "rtu /dev/ttyUSB0 9600 8E1").
  virtual std::string describe() const = 0;
  virtual const ModbusStats& stats() const = 0;
};

// libmodbus backends. Construction never touches the network or the port: the link is opened
// on the first call and reopened after it broke, so a controller can start before its field
// devices are powered.
// What both transports share: the operations over one retry/reconnect session.
class LibmodbusClient : public ModbusClient {
 public:
  ~LibmodbusClient() override;
  LibmodbusClient(const LibmodbusClient&) = delete;
  LibmodbusClient& operator=(const LibmodbusClient&) = delete;

  Result<void> read_holding_registers(int, std::uint16_t, std::span<std::uint16_t>, std::string_view = {}) override;
  Result<void> read_input_registers(int, std::uint16_t, std::span<std::uint16_t>, std::string_view = {}) override;
  Result<void> read_coils(int, std::uint16_t, std::span<std::uint8_t>, std::string_view = {}) override;
  Result<void> read_discrete_inputs(int, std::uint16_t, std::span<std::uint8_t>, std::string_view = {}) override;
  Result<void> write_register(int, std::uint16_t, std::uint16_t, std::string_view = {}) override;
  Result<void> write_registers(int, std::uint16_t, std::span<const std::uint16_t>, std::string_view = {}) override;
  Result<void> write_coil(int, std::uint16_t, bool, std::string_view = {}) override;
  std::string describe() const override;
  const ModbusStats& stats() const override;

 protected:
  struct Impl;
  explicit LibmodbusClient(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

class ModbusTcpClient final : public LibmodbusClient {
 public:
  ModbusTcpClient(ModbusTcpConfig config, ModbusTiming timing = {});
};

class ModbusRtuClient final : public LibmodbusClient {
 public:
  ModbusRtuClient(ModbusRtuConfig config, ModbusTiming timing = {});
};

}  // namespace tf::hal
