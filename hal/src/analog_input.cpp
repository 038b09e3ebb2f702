// Generic single-register analog inputs and the two machine sensors built on them.
#include <cmath>
#include <cstdio>

#include "tf/hal/devices/analog_input.hpp"

namespace tf::hal {
namespace {
std::string hex4(std::uint16_t a) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%04X", a);
  return b;
}
}  // namespace

AnalogInput::AnalogInput(ModbusClient& bus, int unit_id, AnalogInputSpec spec, std::string name)
    : bus_(&bus), unit_id_(unit_id), spec_(std::move(spec)), name_(std::move(name)) {}

Result<double> AnalogInput::read() {
  const std::string what = name_ + " " + std::string(spec_.value.name) + " (" + hex4(spec_.value.address) + ")";
  Result<std::uint16_t> raw = std::uint16_t{0};
  switch (spec_.value.table) {
    case RegisterTable::kInputRegister: raw = bus_->read_input_register(unit_id_, spec_.value.address, what); break;
    case RegisterTable::kHoldingRegister: raw = bus_->read_holding_register(unit_id_, spec_.value.address, what); break;
    default:
      return make_error(HalError::Code::kInvalidConfig, what + ": an analog value must be an input or holding register");
  }
  if (!raw) return raw.error();
  const double v = decode(spec_.value, *raw) + spec_.offset;
  if (v < spec_.min_valid || v > spec_.max_valid) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": reading %g %.*s is outside the valid range %g … %g (sensor or wiring fault?)", v,
                  static_cast<int>(spec_.value.unit.size()), spec_.value.unit.data(), spec_.min_valid, spec_.max_valid);
    return make_error(HalError::Code::kBadResponse, what + buf);
  }
  return v;
}

Result<double> pressure_unit_to_pa(std::string_view unit) {
  if (unit == "Pa") return 1.0;
  if (unit == "kPa") return 1e3;
  if (unit == "mbar" || unit == "hPa") return 100.0;
  if (unit == "bar") return 1e5;
  if (unit == "inHg") return 3386.389;
  return make_error(HalError::Code::kInvalidConfig,
                    "pressure unit '" + std::string(unit) + "' is not one of Pa, kPa, hPa, mbar, bar, inHg");
}

PressureSensor::PressureSensor(ModbusClient& bus, int unit_id, AnalogInputSpec spec, PressureReference reference,
                               std::string name, double atmosphere_pa)
    : input_(bus, unit_id, std::move(spec), std::move(name)), reference_(reference), atmosphere_pa_(atmosphere_pa) {
  auto f = pressure_unit_to_pa(input_.spec().value.unit);
  unit_ok_ = f.ok();
  if (unit_ok_) to_pa_ = *f;
}

Result<double> PressureSensor::read_gauge_pa() {
  if (!unit_ok_) {
    return make_error(HalError::Code::kInvalidConfig, input_.name() + ": " + pressure_unit_to_pa(input_.spec().value.unit).error().message);
  }
  auto v = input_.read();
  if (!v) return v.error();
  const double p = *v * to_pa_;
  return reference_ == PressureReference::kGauge ? p : p - atmosphere_pa_;
}

IrTemperatureSensor::IrTemperatureSensor(ModbusClient& bus, int unit_id, AnalogInputSpec spec, std::string name)
    : input_(bus, unit_id, std::move(spec), std::move(name)) {}

Result<double> IrTemperatureSensor::read_temperature_c() {
  const auto unit = input_.spec().value.unit;
  if (unit != "degC" && unit != "K") {
    return make_error(HalError::Code::kInvalidConfig,
                      input_.name() + ": temperature unit '" + std::string(unit) + "' is not degC or K");
  }
  auto v = input_.read();
  if (!v) return v.error();
  return unit == "K" ? *v - 273.15 : *v;
}

AnalogInputSpec example_vacuum_transducer_spec() {
  AnalogInputSpec s;
  s.value = {"pressure", RegisterTable::kInputRegister, 0x0000, 0.01, true, "kPa", RegisterAccess::kRead,
             "generic Modbus RTU vacuum transmitter (-100…0 kPa as -10000…0 counts): no specific manual, verify", true, true};
  s.offset = 0.0;
  s.min_valid = -105.0;
  s.max_valid = 10.0;
  return s;
}

AnalogInputSpec example_ir_sensor_spec() {
  AnalogInputSpec s;
  s.value = {"temperature", RegisterTable::kInputRegister, 0x0000, 0.1, true, "degC", RegisterAccess::kRead,
             "generic Modbus RTU IR pyrometer (0.1 °C counts): no specific manual, verify", true, true};
  s.offset = 0.0;
  s.min_valid = -20.0;
  s.max_valid = 500.0;
  return s;
}

}  // namespace tf::hal
