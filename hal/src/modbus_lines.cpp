// Digital signals on Modbus points, and opening a configured bus.
#include "tf/hal/modbus_lines.hpp"

#include <cstdio>

namespace tf::hal {
namespace {
std::string point_text(const std::string& name, const ModbusPoint& p) {
  char b[96];
  std::snprintf(b, sizeof b, " (%s 0x%04X", std::string(to_string(p.table)).c_str(), p.address);
  std::string s = name + b;
  if (p.bit >= 0) s += " bit " + std::to_string(p.bit);
  return s + ")";
}
}  // namespace

ModbusDigitalInput::ModbusDigitalInput(ModbusClient& bus, ModbusPoint point, std::string name)
    : bus_(&bus), point_(std::move(point)), name_(std::move(name)) {}

Result<bool> ModbusDigitalInput::read() {
  const std::string what = point_text(name_, point_);
  bool v = false;
  switch (point_.table) {
    case RegisterTable::kCoil: {
      auto r = bus_->read_coil(point_.unit_id, point_.address, what);
      if (!r) return r.error();
      v = *r;
      break;
    }
    case RegisterTable::kDiscreteInput: {
      auto r = bus_->read_discrete_input(point_.unit_id, point_.address, what);
      if (!r) return r.error();
      v = *r;
      break;
    }
    case RegisterTable::kInputRegister:
    case RegisterTable::kHoldingRegister: {
      auto r = point_.table == RegisterTable::kInputRegister
                   ? bus_->read_input_register(point_.unit_id, point_.address, what)
                   : bus_->read_holding_register(point_.unit_id, point_.address, what);
      if (!r) return r.error();
      const int bit = point_.bit < 0 ? 0 : point_.bit;
      v = ((*r >> bit) & 1u) != 0;
      break;
    }
  }
  return point_.invert ? !v : v;
}

ModbusDigitalOutput::ModbusDigitalOutput(ModbusClient& bus, ModbusPoint point, std::string name)
    : bus_(&bus), point_(std::move(point)), name_(std::move(name)) {}

Result<void> ModbusDigitalOutput::write(bool on) {
  const std::string what = point_text(name_, point_);
  const bool level = point_.invert ? !on : on;
  if (point_.table == RegisterTable::kCoil) return bus_->write_coil(point_.unit_id, point_.address, level, what);
  if (point_.table == RegisterTable::kHoldingRegister) {
    const int bit = point_.bit < 0 ? 0 : point_.bit;
    auto cur = bus_->read_holding_register(point_.unit_id, point_.address, what);
    if (!cur) return cur.error();
    const auto mask = static_cast<std::uint16_t>(1u << bit);
    const auto next = static_cast<std::uint16_t>(level ? (*cur | mask) : (*cur & ~mask));
    return bus_->write_register(point_.unit_id, point_.address, next, what);
  }
  return make_error(HalError::Code::kInvalidConfig,
                    what + ": an output must be a coil or a holding register bit, not a " + std::string(to_string(point_.table)));
}

Result<std::unique_ptr<ModbusClient>> open_bus(const BusConfig& bus) {
  if (bus.kind == BusConfig::Kind::kTcp) {
    return std::unique_ptr<ModbusClient>(std::make_unique<ModbusTcpClient>(bus.tcp, bus.timing));
  }
  ModbusRtuConfig rtu = bus.rtu;
  if (rtu.device.empty()) {
    if (!bus.usb) {
      return make_error(HalError::Code::kInvalidConfig, "bus '" + bus.name + "': neither device nor usb identity given");
    }
    auto dev = resolve_serial_port(*bus.usb);
    if (!dev) return make_error(dev.error().code, "bus '" + bus.name + "': " + dev.error().message);
    rtu.device = *dev;
  }
  return std::unique_ptr<ModbusClient>(std::make_unique<ModbusRtuClient>(rtu, bus.timing));
}

}  // namespace tf::hal
