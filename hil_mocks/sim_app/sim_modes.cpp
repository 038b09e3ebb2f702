// thermoform-sim: the controller against tf::hil::SimulatedMachine in this process.
// Lines are in-process ("simulated"), field devices (temperature controllers, drive,
// transducer, IR sensor) are reached over loopback Modbus TCP through the normal hal
// drivers and the normal config path (the machine's machine_config_json()).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <thread>

#include <nlohmann/json.hpp>

#include "sim_app.hpp"
#include "tf/fw/controller_runtime.hpp"
#include "tf/fw/machine_io_hal.hpp"
#include "tf/fw/recipe_json.hpp"
#include "tf/hal/clock.hpp"
#include "tf/hil/simulated_machine.hpp"

namespace tf::sim_app {

using namespace tf::fw;

namespace {

// The simulated machine's clock: the controller runs on simulated time, so a simulation run
// faster than real time keeps every period (heater window, watch periods) in machine seconds.
class SimClock final : public hal::Clock {
 public:
  explicit SimClock(const hil::SimulatedMachine& m) : m_(m) {}
  double now_s() const override { return m_.time_s(); }

 private:
  const hil::SimulatedMachine& m_;
};

struct Setup {
  std::unique_ptr<hil::SimulatedMachine> sim;
  hal::IoConfig io;
  FirmwareConfig cfg;
  Recipe recipe;
  SimulatedLineProvider lines;
};

Setup make_setup(const Options& o, const nlohmann::json& file) {
  Setup s;
  hil::SimulatedMachineOptions mo;
  mo.lines_over_modbus = false;  // switches and SSRs in-process; field devices over Modbus
  s.sim = std::make_unique<hil::SimulatedMachine>(mo);
  nlohmann::json machine = s.sim->machine_config_json();
  auto io = hal::parse_io_config(machine.at("io"));
  if (!io) throw FwError("simulated machine config: " + io.error().message);
  s.io = *io;
  const std::string where = o.config_file.empty() ? std::string("the simulated machine") : o.config_file;
  nlohmann::json firmware = machine.at("firmware");
  const nlohmann::json overrides = file.value("firmware", nlohmann::json::object());
  if (!overrides.is_object()) throw FwError(where + ": \"firmware\" must be an object");
  for (const auto& [k, v] : overrides.items()) firmware[k] = v;
  s.cfg = parse_firmware_config(firmware, where);
  apply_io_equipment(s.cfg, s.io, where);
  s.recipe = sim_default_recipe();
  if (!o.recipe_file.empty()) {
    std::ifstream f(o.recipe_file);
    if (!f) throw FwError(o.recipe_file + ": cannot open the recipe file");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(f);
    } catch (const nlohmann::json::exception& e) {
      throw FwError(o.recipe_file + ": not valid JSON: " + e.what());
    }
    s.recipe = recipe_from_json(j, s.recipe, o.recipe_file);
  }
  hil::SimulatedMachine* m = s.sim.get();
  s.lines.input = [m](hal::InputSignal sig) { return m->input_line(sig); };
  s.lines.output = [m](hal::OutputSignal sig) { return m->output_line(sig); };
  s.lines.zone_ssr = [m](int z) { return m->zone_ssr_line(z); };
  return s;
}

}  // namespace

Recipe sim_default_recipe() {
  Recipe r;
  r.material = Material::kAbs;  // the simulated sheet: 2 mm ABS
  r.heater_mode = HeaterMode::kPercent;
  r.zone_percent = {};
  for (int z = 0; z < 4; ++z) r.zone_percent[static_cast<std::size_t>(z)] = 100.0;
  r.heat_end = HeatEnd::kSheetTemperature;
  r.sheet_target_c = 150.0;
  r.heat_timeout_s = 900.0;
  r.soak_s = 5.0;
  r.raise_speed_m_s = 0.1;
  r.vacuum_target_kpa = -60.0;
  r.vacuum_timeout_s = 15.0;
  r.vacuum_hold_s = 3.0;
  r.use_tank = true;
  r.cool_s = 15.0;
  r.blowoff_s = 1.0;
  r.lower_speed_m_s = 0.1;
  return r;
}

int run_realtime(const Options& o, const nlohmann::json& file) {
  Setup s = make_setup(o, file);
  SimClock clock(*s.sim);
  HalMachineIo mio(s.io, s.cfg, clock, &s.lines);
  HostMailbox mb(s.recipe);
  ControllerRuntime rt(s.cfg, mio, mb, clock);
  auto server = start_host_server(mb, s.cfg, o.modbus_tcp, o.modbus_rtu, o.server, "thermoform-sim");
  if (!o.no_sheet) s.sim->set_sheet_clamped(true);
  s.sim->start_realtime(o.speed);
  mio.poll();
  mio.start_polling(0.01 / o.speed);
  rt.start(kTickPeriodS / o.speed);
  std::cerr << "thermoform-sim: the controller running against the simulated machine at " << o.speed << "x real time"
            << (o.no_sheet ? "" : " (sheet clamped)") << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  State last = State::kFault;
  bool first = true;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto st = mb.latest();
    if (first || st.out.state != last) {
      std::fprintf(stderr, "thermoform-sim: t=%.1fs state=%s sheet=%.1fC pressure=%.1fkPa%s%s\n", clock.now_s(),
                   state_name(st.out.state), st.in.sheet_temperature_c.value, st.in.chamber_pressure_kpa.value,
                   st.out.fault_cause != FaultCause::kNone ? " fault=" : "",
                   st.out.fault_cause != FaultCause::kNone ? fault_name(st.out.fault_cause) : "");
      last = st.out.state;
      first = false;
    }
    if (o.duration_s > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > o.duration_s) break;
  }
  rt.stop();
  if (server) server->stop();
  mio.stop_polling();
  mio.write_safe_outputs();
  s.sim->stop_realtime();
  return 0;
}

int run_demo_cycle(const Options& o, const nlohmann::json& file) {
  Setup s = make_setup(o, file);
  s.cfg.host_heartbeat_timeout_s = 0.0;  // no host in the demo: the demo itself starts the cycle
  hal::ManualClock clock(s.sim->time_s());
  HalMachineIo mio(s.io, s.cfg, clock, &s.lines);
  HostMailbox mb(s.recipe);
  ControllerRuntime rt(s.cfg, mio, mb, clock);
  s.sim->set_sheet_clamped(true);
  // Lock-step: plant step, field-device poll every 10 ticks (10 Hz, as a real RS-485 bus
  // manages for this many devices), control tick — as fast as the loopback Modbus allows.
  const auto wall0 = std::chrono::steady_clock::now();
  bool started = false;
  State last = State::kIdle;
  double phase_start = clock.now_s();
  double max_speed = 0.0, min_pressure = 0.0, max_sheet = 0.0;
  // One line per phase: its start, the sheet temperature and chamber pressure at its end,
  // the fastest platform speed seen in it, its duration.
  std::printf("%-8s %9s %9s %10s %14s   %s\n", "phase", "start_s", "end_sheet_c", "end_kpa", "max_mm_s", "duration");
  auto print_phase_end = [&](State st, double end_s) {
    std::printf("%-8s %9.1f %9.1f %10.1f %14.1f   %.1f s", state_name(st), phase_start, s.sim->readings().ir_sheet_c,
                s.sim->readings().chamber_gauge_kpa, max_speed * 1e3, end_s - phase_start);
    if (st == State::kHeat || st == State::kSoak) std::printf(", sheet max %.1f C", max_sheet);
    if (st == State::kRaise || st == State::kLower) std::printf(", peak speed %.1f mm/s", max_speed * 1e3);
    if (st == State::kVacuum || st == State::kCool) std::printf(", lowest %.1f kPa", min_pressure);
    std::printf("\n");
  };
  const double limit_s = clock.now_s() + 1800.0;
  long k = 0;
  while (clock.now_s() < limit_s && !g_stop) {
    s.sim->step(kTickPeriodS);
    clock.set(s.sim->time_s());
    if (k % 10 == 0) mio.poll();
    const Outputs& out = rt.tick_once();
    ++k;
    const auto snap = mb.latest();
    max_speed = std::max(max_speed, std::abs(s.sim->state().platform_speed_m_s));
    min_pressure = std::min(min_pressure, snap.in.chamber_pressure_kpa.value);
    max_sheet = std::max(max_sheet, snap.in.sheet_temperature_c.value);
    if (out.state != last) {
      if (last != State::kIdle) print_phase_end(last, clock.now_s());
      last = out.state;
      phase_start = clock.now_s();
      max_speed = 0.0;
      min_pressure = 0.0;
      max_sheet = 0.0;
    }
    if (out.state == State::kReady && !started) {
      mb.post_command(Command::kStart);
      started = true;
    }
    if (out.state == State::kDone || out.state == State::kFault || out.state == State::kAborted) break;
  }
  const Outputs& out = rt.core().outputs();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::printf("%-8s %9.1f %9.1f %10.1f\n", state_name(out.state), clock.now_s(), s.sim->readings().ir_sheet_c,
              s.sim->readings().chamber_gauge_kpa);
  std::printf("cycle: %s after %.1f simulated s in %.2f s wall (%ld ticks, %llu field-device polls), cycles=%u\n",
              state_name(out.state), clock.now_s(), wall, k, static_cast<unsigned long long>(mio.polls()), out.cycle_count);
  if (out.state != State::kDone) {
    std::printf("fault: %s: %s\n", fault_name(out.fault_cause), fault_remedy(out.fault_cause));
    return 1;
  }
  return 0;
}

}  // namespace tf::sim_app
