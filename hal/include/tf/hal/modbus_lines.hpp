#pragma once
// Digital lines on a Modbus device (a remote I/O module, a PLC): a coil, a discrete input
// or one bit of a register. They use the bus's client, so call them from its poller thread.
#include "tf/hal/digital_line.hpp"
#include "tf/hal/machine_config.hpp"
#include "tf/hal/modbus_client.hpp"

namespace tf::hal {

class ModbusDigitalInput final : public DigitalInput {
 public:
  ModbusDigitalInput(ModbusClient& bus, ModbusPoint point, std::string name);
  Result<bool> read() override;

 private:
  ModbusClient* bus_;
  ModbusPoint point_;
  std::string name_;
};

// Coils are written with FC 05; a register bit with a read-modify-write (FC 03 then FC 06).
class ModbusDigitalOutput final : public DigitalOutput {
 public:
  ModbusDigitalOutput(ModbusClient& bus, ModbusPoint point, std::string name);
  Result<void> write(bool on) override;

 private:
  ModbusClient* bus_;
  ModbusPoint point_;
  std::string name_;
};

// Opens a bus from its config: resolves a USB identity to a device path first (kNotFound /
// kInvalidConfig from resolve_serial_port), then builds the TCP or RTU client.
Result<std::unique_ptr<ModbusClient>> open_bus(const BusConfig& bus);

}  // namespace tf::hal
