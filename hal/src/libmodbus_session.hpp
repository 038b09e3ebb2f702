#pragma once
// Private: one libmodbus context with the retry / reconnect policy shared by the TCP and RTU
// clients. Not thread-safe (see modbus_client.hpp).
#include <modbus/modbus.h>

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include "tf/hal/modbus_client.hpp"

namespace tf::hal::detail {

class LibmodbusSession {
 public:
  // make_context builds a fresh (unconnected) context, or nullptr with errno set.
  LibmodbusSession(std::function<modbus_t*()> make_context, std::string description, ModbusTiming timing, bool is_tcp);
  ~LibmodbusSession();
  LibmodbusSession(const LibmodbusSession&) = delete;
  LibmodbusSession& operator=(const LibmodbusSession&) = delete;

  // Runs `op` (a libmodbus call returning the count done or -1) with retries. `item`
  // describes the request for messages ("holding 0x2000 x2"); `expected` is the count that
  // means success.
  Result<void> run(int unit_id, std::string_view what, const std::string& item, int expected,
                   const std::function<int(modbus_t*)>& op);

  const std::string& description() const { return description_; }
  const ModbusStats& stats() const { return stats_; }

 private:
  Result<void> ensure_connected();
  void drop_link();

  std::function<modbus_t*()> make_context_;
  std::string description_;
  ModbusTiming timing_;
  bool is_tcp_;
  modbus_t* ctx_ = nullptr;
  bool connected_ = false;
  bool ever_connected_ = false;
  ModbusStats stats_;
};

// Validates unit id and counts before anything goes on the wire.
Result<void> check_request(int unit_id, std::size_t count, std::size_t max_count, std::string_view what);
std::string item_text(std::string_view table, std::uint16_t address, std::size_t count);

}  // namespace tf::hal::detail
