// Temperature-controller driver: follows the profile table; the only family-specific code is
// the write protocol (E5CC operation commands) and the decimal-point scaling (TK).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tf/hal/devices/temperature_controller.hpp"

namespace tf::hal {
namespace {

std::string hex4(std::uint16_t a) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04X", a);
  return b;
}

Result<std::uint16_t> read_one(ModbusClient& bus, int unit, const RegisterSpec& s, const std::string& what) {
  switch (s.table) {
    case RegisterTable::kHoldingRegister: return bus.read_holding_register(unit, s.address, what);
    case RegisterTable::kInputRegister: return bus.read_input_register(unit, s.address, what);
    case RegisterTable::kCoil: {
      auto r = bus.read_coil(unit, s.address, what);
      if (!r) return r.error();
      return static_cast<std::uint16_t>(*r ? 1 : 0);
    }
    case RegisterTable::kDiscreteInput: {
      auto r = bus.read_discrete_input(unit, s.address, what);
      if (!r) return r.error();
      return static_cast<std::uint16_t>(*r ? 1 : 0);
    }
  }
  return make_error(HalError::Code::kInvalidArgument, what + ": unknown table");
}

}  // namespace

TemperatureController::TemperatureController(ModbusClient& bus, int unit_id, TemperatureControllerProfile profile,
                                             std::string name)
    : bus_(&bus), unit_id_(unit_id), profile_(std::move(profile)), name_(std::move(name)) {}

std::string TemperatureController::what(const RegisterSpec& spec) const {
  return std::string(profile_.display_name) + " " + name_ + " " + std::string(spec.name) + " (" + hex4(spec.address) + ")";
}

Result<std::uint16_t> TemperatureController::read_raw(const RegisterSpec& spec) {
  if (!spec.present) {
    return make_error(HalError::Code::kInvalidArgument,
                      std::string(profile_.display_name) + " " + name_ + ": the profile has no " + std::string(spec.name));
  }
  return read_one(*bus_, unit_id_, spec, what(spec));
}

Result<void> TemperatureController::write_raw(const RegisterSpec& spec, std::uint16_t raw) {
  if (!spec.present) {
    return make_error(HalError::Code::kInvalidArgument,
                      std::string(profile_.display_name) + " " + name_ + ": the profile has no " + std::string(spec.name));
  }
  if (spec.table == RegisterTable::kCoil) return bus_->write_coil(unit_id_, spec.address, raw != 0, what(spec));
  if (spec.table == RegisterTable::kHoldingRegister) return bus_->write_register(unit_id_, spec.address, raw, what(spec));
  return make_error(HalError::Code::kInvalidConfig, what(spec) + ": a " + std::string(to_string(spec.table)) +
                                                        " cannot be written");
}

double TemperatureController::temperature_scale() const {
  return decimals_ > 0 ? std::pow(10.0, -decimals_) : 1.0;
}

Result<void> TemperatureController::prepare() {
  if (profile_.decimal_point.present) {
    auto dp = read_raw(profile_.decimal_point);
    if (!dp) return dp.error();
    if (*dp > 3) {
      return make_error(HalError::Code::kBadResponse,
                        what(profile_.decimal_point) + ": decimal point " + std::to_string(*dp) + " is outside 0…3");
    }
    decimals_ = *dp;
  }
  if (profile_.protocol == TemperatureWriteProtocol::kOmronOperationCommands) {
    // H175: writes are refused until "communications writing" is ON; RAM write mode keeps
    // frequent setpoint changes out of the non-volatile memory (limited write cycles).
    if (auto r = write_raw(profile_.operation_command, e5cc_command::kCommunicationsWritingOn); !r) return r;
    if (auto r = write_raw(profile_.operation_command, e5cc_command::kRamWriteMode); !r) return r;
  }
  prepared_ = true;
  return ok();
}

Result<double> TemperatureController::read_temperature(const RegisterSpec& spec) {
  if (profile_.decimal_point.present && decimals_ < 0) {
    auto dp = read_raw(profile_.decimal_point);
    if (!dp) return dp.error();
    if (*dp > 3) {
      return make_error(HalError::Code::kBadResponse,
                        what(profile_.decimal_point) + ": decimal point " + std::to_string(*dp) + " is outside 0…3");
    }
    decimals_ = *dp;
  }
  auto raw = read_raw(spec);
  if (!raw) return raw.error();
  return decode(spec, *raw) * temperature_scale();
}

Result<double> TemperatureController::read_scaled(const RegisterSpec& spec) {
  auto raw = read_raw(spec);
  if (!raw) return raw.error();
  return decode(spec, *raw);
}

Result<double> TemperatureController::read_pv_c() { return read_temperature(profile_.pv); }
Result<double> TemperatureController::read_setpoint_c() { return read_temperature(profile_.sp_read); }
Result<double> TemperatureController::read_mv_percent() { return read_scaled(profile_.mv_heating); }
Result<double> TemperatureController::read_heater_current_a() {
  if (!profile_.heater_current.present) return 0.0;
  return read_scaled(profile_.heater_current);
}
Result<TemperatureStatus> TemperatureController::read_status() {
  auto raw = read_raw(profile_.status);
  if (!raw) return raw.error();
  return decode_temperature_status(profile_.bits, *raw);
}

Result<TemperatureReading> TemperatureController::read_all() {
  // Block reads over runs of adjacent rows only (E5CC 2000h–2004h in one read; TK 03E8h–03E9h,
  // 03EBh–03ECh, 03EEh–03EFh in three): a device answers a read that covers an address it
  // does not serve with exception 02, so a block never spans a gap between rows.
  std::vector<const RegisterSpec*> rows = {&profile_.pv, &profile_.status, &profile_.sp_read, &profile_.mv_heating};
  if (profile_.heater_current.present) rows.push_back(&profile_.heater_current);
  if (profile_.decimal_point.present) rows.push_back(&profile_.decimal_point);
  std::sort(rows.begin(), rows.end(), [](const RegisterSpec* a, const RegisterSpec* b) {
    return a->table != b->table ? a->table < b->table : a->address < b->address;
  });
  std::vector<std::pair<const RegisterSpec*, std::uint16_t>> raw;  // row, value
  const std::string w = std::string(profile_.display_name) + " " + name_ + " status block";
  for (std::size_t i = 0; i < rows.size();) {
    std::size_t j = i + 1;
    const bool blockable = rows[i]->table == RegisterTable::kHoldingRegister || rows[i]->table == RegisterTable::kInputRegister;
    while (blockable && j < rows.size() && rows[j]->table == rows[i]->table &&
           rows[j]->address == rows[j - 1]->address + 1u && j - i < 125)
      ++j;
    if (j - i == 1) {
      auto r = read_raw(*rows[i]);
      if (!r) return r.error();
      raw.emplace_back(rows[i], *r);
    } else {
      std::vector<std::uint16_t> block(j - i);
      auto r = rows[i]->table == RegisterTable::kHoldingRegister
                   ? bus_->read_holding_registers(unit_id_, rows[i]->address, block, w)
                   : bus_->read_input_registers(unit_id_, rows[i]->address, block, w);
      if (!r) return r.error();
      for (std::size_t k = i; k < j; ++k) raw.emplace_back(rows[k], block[k - i]);
    }
    i = j;
  }
  auto at = [&](const RegisterSpec& s) {
    for (const auto& [row, v] : raw)
      if (row == &s) return v;
    return std::uint16_t{0};
  };
  if (profile_.decimal_point.present) {
    const auto dp = at(profile_.decimal_point);
    if (dp > 3) {
      return make_error(HalError::Code::kBadResponse,
                        what(profile_.decimal_point) + ": decimal point " + std::to_string(dp) + " is outside 0…3");
    }
    decimals_ = dp;
  }
  TemperatureReading out;
  const double ts = temperature_scale();
  out.pv_c = decode(profile_.pv, at(profile_.pv)) * ts;
  out.setpoint_c = decode(profile_.sp_read, at(profile_.sp_read)) * ts;
  out.mv_percent = decode(profile_.mv_heating, at(profile_.mv_heating));
  out.heater_current_a = profile_.heater_current.present ? decode(profile_.heater_current, at(profile_.heater_current)) : 0.0;
  out.status = decode_temperature_status(profile_.bits, at(profile_.status));
  return out;
}

Result<void> TemperatureController::write_setpoint_c(double setpoint_c) {
  if (!prepared_ || (profile_.decimal_point.present && decimals_ < 0)) {
    if (auto p = prepare(); !p) return p;
  }
  RegisterSpec spec = profile_.sp_write;
  if (profile_.decimal_point.present) spec.scale = spec.scale * temperature_scale();
  auto raw = encode(spec, setpoint_c);
  if (!raw) return make_error(raw.error().code, what(spec) + ": " + raw.error().message);
  auto w = write_raw(spec, *raw);
  if (!w && w.error().code == HalError::Code::kBadResponse) {
    // The device refused: after a power cycle an E5CC has communications writing OFF again.
    // Redo the write sequence once, then give up with the device's answer.
    prepared_ = false;
    if (auto p = prepare(); !p) return p;
    return write_raw(spec, *raw);
  }
  return w;
}

Result<void> TemperatureController::set_running(bool run) {
  if (profile_.protocol == TemperatureWriteProtocol::kOmronOperationCommands) {
    if (!prepared_) {
      if (auto p = prepare(); !p) return p;
    }
    return write_raw(profile_.operation_command, run ? e5cc_command::kRun : e5cc_command::kStop);
  }
  // TK: coil 0, 1 = stop.
  return write_raw(profile_.run_stop, run ? 0 : 1);
}

}  // namespace tf::hal
