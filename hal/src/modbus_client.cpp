// libmodbus TCP and RTU clients: request validation, then the shared retry/reconnect session.
#include "tf/hal/modbus_client.hpp"

#include <cstdio>

#include "libmodbus_session.hpp"

namespace tf::hal {

// --- one-value conveniences -------------------------------------------------------------
Result<std::uint16_t> ModbusClient::read_holding_register(int unit_id, std::uint16_t address, std::string_view what) {
  std::uint16_t v = 0;
  if (auto r = read_holding_registers(unit_id, address, std::span<std::uint16_t>(&v, 1), what); !r) return r.error();
  return v;
}
Result<std::uint16_t> ModbusClient::read_input_register(int unit_id, std::uint16_t address, std::string_view what) {
  std::uint16_t v = 0;
  if (auto r = read_input_registers(unit_id, address, std::span<std::uint16_t>(&v, 1), what); !r) return r.error();
  return v;
}
Result<bool> ModbusClient::read_coil(int unit_id, std::uint16_t address, std::string_view what) {
  std::uint8_t v = 0;
  if (auto r = read_coils(unit_id, address, std::span<std::uint8_t>(&v, 1), what); !r) return r.error();
  return v != 0;
}
Result<bool> ModbusClient::read_discrete_input(int unit_id, std::uint16_t address, std::string_view what) {
  std::uint8_t v = 0;
  if (auto r = read_discrete_inputs(unit_id, address, std::span<std::uint8_t>(&v, 1), what); !r) return r.error();
  return v != 0;
}

namespace {

using detail::check_request;
using detail::item_text;
using detail::LibmodbusSession;

// The operations, written once for both transports.
struct Ops {
  LibmodbusSession& s;

  Result<void> read_regs(bool input, int unit, std::uint16_t addr, std::span<std::uint16_t> out, std::string_view what) {
    if (auto c = check_request(unit, out.size(), MODBUS_MAX_READ_REGISTERS, what); !c) return c;
    const int n = static_cast<int>(out.size());
    return s.run(unit, what, item_text(input ? "input_register" : "holding_register", addr, out.size()), n,
                 [&](modbus_t* ctx) {
                   return input ? modbus_read_input_registers(ctx, addr, n, out.data())
                                : modbus_read_registers(ctx, addr, n, out.data());
                 });
  }
  Result<void> read_bits(bool input, int unit, std::uint16_t addr, std::span<std::uint8_t> out, std::string_view what) {
    if (auto c = check_request(unit, out.size(), MODBUS_MAX_READ_BITS, what); !c) return c;
    const int n = static_cast<int>(out.size());
    return s.run(unit, what, item_text(input ? "discrete_input" : "coil", addr, out.size()), n, [&](modbus_t* ctx) {
      return input ? modbus_read_input_bits(ctx, addr, n, out.data()) : modbus_read_bits(ctx, addr, n, out.data());
    });
  }
  Result<void> write_reg(int unit, std::uint16_t addr, std::uint16_t value, std::string_view what) {
    if (auto c = check_request(unit, 1, 1, what); !c) return c;
    return s.run(unit, what, item_text("write holding_register", addr, 1), 1,
                 [&](modbus_t* ctx) { return modbus_write_register(ctx, addr, value); });
  }
  Result<void> write_regs(int unit, std::uint16_t addr, std::span<const std::uint16_t> values, std::string_view what) {
    if (auto c = check_request(unit, values.size(), MODBUS_MAX_WRITE_REGISTERS, what); !c) return c;
    const int n = static_cast<int>(values.size());
    return s.run(unit, what, item_text("write holding_register", addr, values.size()), n,
                 [&](modbus_t* ctx) { return modbus_write_registers(ctx, addr, n, values.data()); });
  }
  Result<void> write_bit(int unit, std::uint16_t addr, bool on, std::string_view what) {
    if (auto c = check_request(unit, 1, 1, what); !c) return c;
    return s.run(unit, what, item_text("write coil", addr, 1), 1,
                 [&](modbus_t* ctx) { return modbus_write_bit(ctx, addr, on ? 1 : 0); });
  }
};

std::string rtu_description(const ModbusRtuConfig& c) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " %d %d%c%d", c.baud, c.data_bits, c.parity, c.stop_bits);
  return "rtu " + c.device + buf;
}

}  // namespace

// --- both transports ---------------------------------------------------------------------
struct LibmodbusClient::Impl {
  LibmodbusSession session;
};

LibmodbusClient::LibmodbusClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LibmodbusClient::~LibmodbusClient() = default;
Result<void> LibmodbusClient::read_holding_registers(int u, std::uint16_t a, std::span<std::uint16_t> o, std::string_view w) {
  return Ops{impl_->session}.read_regs(false, u, a, o, w);
}
Result<void> LibmodbusClient::read_input_registers(int u, std::uint16_t a, std::span<std::uint16_t> o, std::string_view w) {
  return Ops{impl_->session}.read_regs(true, u, a, o, w);
}
Result<void> LibmodbusClient::read_coils(int u, std::uint16_t a, std::span<std::uint8_t> o, std::string_view w) {
  return Ops{impl_->session}.read_bits(false, u, a, o, w);
}
Result<void> LibmodbusClient::read_discrete_inputs(int u, std::uint16_t a, std::span<std::uint8_t> o, std::string_view w) {
  return Ops{impl_->session}.read_bits(true, u, a, o, w);
}
Result<void> LibmodbusClient::write_register(int u, std::uint16_t a, std::uint16_t v, std::string_view w) {
  return Ops{impl_->session}.write_reg(u, a, v, w);
}
Result<void> LibmodbusClient::write_registers(int u, std::uint16_t a, std::span<const std::uint16_t> v, std::string_view w) {
  return Ops{impl_->session}.write_regs(u, a, v, w);
}
Result<void> LibmodbusClient::write_coil(int u, std::uint16_t a, bool on, std::string_view w) {
  return Ops{impl_->session}.write_bit(u, a, on, w);
}
std::string LibmodbusClient::describe() const { return impl_->session.description(); }
const ModbusStats& LibmodbusClient::stats() const { return impl_->session.stats(); }

// --- the transports differ only in how the libmodbus context is made ----------------------
ModbusTcpClient::ModbusTcpClient(ModbusTcpConfig config, ModbusTiming timing)
    : LibmodbusClient(std::unique_ptr<Impl>(new Impl{LibmodbusSession(
          [c = config] { return modbus_new_tcp_pi(c.host.c_str(), std::to_string(c.port).c_str()); },
          "tcp " + config.host + ":" + std::to_string(config.port), timing, true)})) {}

ModbusRtuClient::ModbusRtuClient(ModbusRtuConfig config, ModbusTiming timing)
    : LibmodbusClient(std::unique_ptr<Impl>(new Impl{LibmodbusSession(
          [c = config]() -> modbus_t* {
            return modbus_new_rtu(c.device.c_str(), c.baud, c.parity, c.data_bits, c.stop_bits);
          },
          rtu_description(config), timing, false)})) {}

}  // namespace tf::hal
