#pragma once
// Generic "Modbus analog input" devices: one register, scaled and offset. Vacuum transducers
// and IR pyrometers vary too much between makers for a fixed profile; the config names the
// register, and the example profiles below are starting points marked "verify".
#include <string>
#include <string_view>

#include "tf/hal/modbus_client.hpp"
#include "tf/hal/register_spec.hpp"

namespace tf::hal {

struct AnalogInputSpec {
  RegisterSpec value;  // value.unit names the unit of raw*scale+offset ("kPa", "degC", ...)
  double offset = 0.0;
  // Valid range of the reading in value.unit; outside it read() returns kBadResponse
  // (a broken 4–20 mA loop reads as a value far below the range).
  double min_valid = -1e300;
  double max_valid = 1e300;
};

// Generic single-register input reading value.unit.
class AnalogInput {
 public:
  AnalogInput(ModbusClient& bus, int unit_id, AnalogInputSpec spec, std::string name);
  // raw*scale+offset in spec.value.unit.
  Result<double> read();
  const AnalogInputSpec& spec() const { return spec_; }
  const std::string& name() const { return name_; }

 private:
  ModbusClient* bus_;
  int unit_id_;
  AnalogInputSpec spec_;
  std::string name_;
};

// Multiplier from a unit word to SI (Pa for pressure, kelvin offsets are not involved:
// temperatures stay in °C). kInvalidConfig for units we do not know.
Result<double> pressure_unit_to_pa(std::string_view unit);  // "Pa", "kPa", "mbar", "bar", "inHg"

enum class PressureReference { kGauge, kAbsolute };

// Vacuum transducer: returns GAUGE pressure in Pa (negative under vacuum) whatever the device
// reports; an absolute transducer is converted with atmosphere_pa.
class PressureSensor {
 public:
  PressureSensor(ModbusClient& bus, int unit_id, AnalogInputSpec spec, PressureReference reference,
                 std::string name, double atmosphere_pa = 101325.0);
  Result<double> read_gauge_pa();
  const AnalogInput& input() const { return input_; }

 private:
  AnalogInput input_;
  PressureReference reference_;
  double atmosphere_pa_;
  double to_pa_ = 1.0;
  bool unit_ok_ = false;
};

// Sheet IR pyrometer: °C ("degC") or K in the spec.
class IrTemperatureSensor {
 public:
  IrTemperatureSensor(ModbusClient& bus, int unit_id, AnalogInputSpec spec, std::string name);
  Result<double> read_temperature_c();
  const AnalogInput& input() const { return input_; }

 private:
  AnalogInput input_;
};

// Example profiles (starting points for a config; every entry marked verify).
AnalogInputSpec example_vacuum_transducer_spec();  // 4–20 mA transducer −100…0 kPa through a Modbus AI module
AnalogInputSpec example_ir_sensor_spec();          // IR pyrometer with a Modbus RTU output, 0.1 °C counts

}  // namespace tf::hal
