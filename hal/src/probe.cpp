#include "tf/hal/probe.hpp"

#include <memory>
#include <nlohmann/json.hpp>

#include "tf/hal/modbus_lines.hpp"

namespace tf::hal {
namespace {

nlohmann::json error_json(const HalError& e) { return {{"error", e.message}, {"code", to_string(e.code)}}; }

}  // namespace

nlohmann::json probe_io(const IoConfig& io) {
  nlohmann::json out;
  std::map<std::string, std::unique_ptr<ModbusClient>> buses;
  out["buses"] = nlohmann::json::object();
  for (const auto& [name, cfg] : io.buses) {
    auto b = open_bus(cfg);
    if (!b) {
      out["buses"][name] = error_json(b.error());
      continue;
    }
    out["buses"][name] = {{"description", (*b)->describe()}};
    buses.emplace(name, std::move(*b));
  }
  auto bus_of = [&](const std::string& name) -> ModbusClient* {
    auto it = buses.find(name);
    return it == buses.end() ? nullptr : it->second.get();
  };
  auto no_bus = [&](const std::string& name) {
    return nlohmann::json{{"error", "bus '" + name + "' did not open (see buses)"}, {"code", "disconnected"}};
  };

  out["inputs"] = nlohmann::json::object();
  for (const auto& [signal, line] : io.inputs) {
    const std::string key(to_string(signal));
    switch (line.kind) {
      case LineConfig::Kind::kSimulated: out["inputs"][key] = {{"skipped", "simulated line"}}; break;
      case LineConfig::Kind::kGpio: {
        auto in = GpiodInput::open(line.gpio);
        if (!in) {
          out["inputs"][key] = error_json(in.error());
          break;
        }
        auto v = (*in)->read();
        out["inputs"][key] = v ? nlohmann::json{{"value", *v}} : error_json(v.error());
        break;
      }
      case LineConfig::Kind::kModbus: {
        ModbusClient* b = bus_of(line.modbus.bus);
        if (!b) {
          out["inputs"][key] = no_bus(line.modbus.bus);
          break;
        }
        ModbusDigitalInput in(*b, line.modbus, key);
        auto v = in.read();
        out["inputs"][key] = v ? nlohmann::json{{"value", *v}} : error_json(v.error());
        break;
      }
    }
  }

  out["heater_zones"] = nlohmann::json::array();
  for (const auto& z : io.heater_zones) {
    nlohmann::json zj = {{"name", z.name}};
    if (z.temperature_controller) {
      const auto& tc = *z.temperature_controller;
      ModbusClient* b = bus_of(tc.bus);
      if (!b) {
        zj["temperature_controller"] = no_bus(tc.bus);
      } else {
        TemperatureController dev(*b, tc.unit_id, tc.profile, tc.name);
        auto r = dev.read_all();
        if (!r) {
          zj["temperature_controller"] = error_json(r.error());
        } else {
          zj["temperature_controller"] = {{"pv_c", r->pv_c},
                                          {"setpoint_c", r->setpoint_c},
                                          {"mv_percent", r->mv_percent},
                                          {"heater_current_a", r->heater_current_a},
                                          {"status_raw", r->status.raw},
                                          {"heater_burnout", r->status.heater_burnout},
                                          {"ssr_short", r->status.ssr_short},
                                          {"input_error", r->status.input_error}};
        }
      }
    }
    out["heater_zones"].push_back(std::move(zj));
  }

  if (io.platform_drive) {
    const auto& d = *io.platform_drive;
    ModbusClient* b = bus_of(d.bus);
    if (!b) {
      out["platform_drive"] = no_bus(d.bus);
    } else {
      PlatformDrive drive(*b, d.unit_id, d.profile, d.name);
      auto s = drive.read_status();
      out["platform_drive"] = s ? nlohmann::json{{"running", s->running},
                                                 {"reverse", s->direction == DriveDirection::kReverse},
                                                 {"faulted", s->faulted},
                                                 {"fault_code", s->fault_code},
                                                 {"output_frequency_hz", s->output_frequency_hz},
                                                 {"output_current_a", s->output_current_a}}
                                : error_json(s.error());
    }
  }
  if (io.vacuum_sensor) {
    const auto& v = *io.vacuum_sensor;
    ModbusClient* b = bus_of(v.bus);
    if (!b) {
      out["vacuum_sensor"] = no_bus(v.bus);
    } else {
      PressureSensor sensor(*b, v.unit_id, v.spec, v.reference, v.name, v.atmosphere_pa);
      auto p = sensor.read_gauge_pa();
      out["vacuum_sensor"] = p ? nlohmann::json{{"gauge_pressure_kpa", *p / 1000.0}} : error_json(p.error());
    }
  }
  if (io.sheet_temperature_sensor) {
    const auto& s = *io.sheet_temperature_sensor;
    ModbusClient* b = bus_of(s.bus);
    if (!b) {
      out["sheet_temperature_sensor"] = no_bus(s.bus);
    } else {
      IrTemperatureSensor sensor(*b, s.unit_id, s.spec, s.name);
      auto t = sensor.read_temperature_c();
      out["sheet_temperature_sensor"] = t ? nlohmann::json{{"temperature_c", *t}} : error_json(t.error());
    }
  }
  return out;
}

}  // namespace tf::hal
