// The form-cycle state machine and its interlocks (see control_core.hpp and docs/firmware.md).
// Order inside one tick: heartbeat → interlocks (may latch Fault) → reset → state logic
// (may latch a timeout fault) → safe outputs forced if the state is Fault or Aborted. So the
// outputs returned by the tick that first sees a fault are already safe.
#include "tf/fw/control_core.hpp"

#include <algorithm>
#include <cmath>

#include "tf/hal/controller_register_map.hpp"

namespace tf::fw {

const char* state_name(State s) {
  switch (s) {
    case State::kIdle: return "idle";
    case State::kReady: return "ready";
    case State::kHeat: return "heat";
    case State::kSoak: return "soak";
    case State::kRaise: return "raise";
    case State::kVacuum: return "vacuum";
    case State::kCool: return "cool";
    case State::kRelease: return "release";
    case State::kLower: return "lower";
    case State::kDone: return "done";
    case State::kAborted: return "aborted";
    case State::kFault: return "fault";
  }
  return "unknown";
}

bool is_cycle_state(State s) {
  return s == State::kHeat || s == State::kSoak || s == State::kRaise || s == State::kVacuum || s == State::kCool ||
         s == State::kRelease || s == State::kLower;
}

void apply_safe_outputs(Outputs& out) {
  out.zone_ssr_on.fill(false);
  out.zone_duty.fill(0.0);
  out.heater_contactor = false;
  out.platform_speed_m_s = 0.0;
  out.platform_run = false;
  out.vacuum_pump = false;
  out.vacuum_valve = false;
  out.tank_valve = false;
  out.vent_valve = true;
  out.blowoff_valve = false;
  out.cooling_fan = false;
  out.heat_power_w = 0.0;
}

bool outputs_are_safe(const Outputs& out) {
  for (bool on : out.zone_ssr_on)
    if (on) return false;
  return !out.heater_contactor && out.platform_speed_m_s == 0.0 && !out.platform_run && !out.vacuum_pump &&
         !out.vacuum_valve && !out.tank_valve && out.vent_valve && !out.blowoff_valve;
}

ControlCore::ControlCore(const FirmwareConfig& config) : cfg_(config), heaters_(config) {
  validate_firmware_config(cfg_, "firmware config");
  apply_safe_outputs(out_);
}

bool ControlCore::sensor_fresh(const SensorValue& v, double now_s) const {
  const double since = v.updated_s >= 0.0 ? v.updated_s : start_s_;
  return now_s - since <= cfg_.field_device_timeout_s;
}

double ControlCore::sheet_limit_c() const {
  // Outside a cycle only the machine limit; in a cycle also the material's cap plus the
  // runaway hysteresis (the closed loop may overshoot a target set at the cap by that much).
  double lim = std::min(cfg_.machine_max_sheet_c, cfg_.sheet_max_c);
  if (is_cycle_state(out_.state))
    lim = std::min(lim, material_max_temperature_c(recipe_.material) + cfg_.runaway_hysteresis_c);
  return lim;
}

FaultCause ControlCore::present_condition(const Inputs& in, double now_s, int& zone) const {
  zone = -1;
  if (!in.estop_ok) return FaultCause::kEstop;
  if (!in.digital_io_ok || !in.output_write_ok) return FaultCause::kIoFailure;
  if (in.platform_top_limit && in.platform_bottom_limit) return FaultCause::kLimitConflict;
  // A sensor that was never read is tolerated for one field-device timeout after start-up.
  auto sensor = [&](const SensorValue& v, double lo, double hi) {
    if (!sensor_fresh(v, now_s)) return FaultCause::kFieldDeviceTimeout;
    if (v.updated_s < 0.0) return FaultCause::kNone;
    if (!v.valid || !std::isfinite(v.value) || v.value < lo || v.value > hi) return FaultCause::kSensorFault;
    return FaultCause::kNone;
  };
  for (int z = 0; z < cfg_.zone_count; ++z) {
    const auto& zc = cfg_.zones[static_cast<std::size_t>(z)];
    if (!zc.has_temperature_sensor) continue;
    const auto& zi = in.zones[static_cast<std::size_t>(z)];
    zone = z;
    if (FaultCause f = sensor(zi.temperature_c, cfg_.zone_min_c, cfg_.zone_max_c); f != FaultCause::kNone) return f;
    if (zi.temperature_c.updated_s >= 0.0) {
      if (zi.status_ssr_short) return FaultCause::kSsrShort;
      if (zi.status_heater_burnout) return FaultCause::kHeaterBurnout;
      if (zi.temperature_c.value > zc.max_temperature_c) return FaultCause::kZoneOverTemperature;
    }
  }
  zone = -1;
  if (cfg_.has_ir_sensor) {
    if (FaultCause f = sensor(in.sheet_temperature_c, cfg_.sheet_min_c, cfg_.sheet_max_c); f != FaultCause::kNone)
      return f;
    if (in.sheet_temperature_c.updated_s >= 0.0 && in.sheet_temperature_c.value > sheet_limit_c())
      return FaultCause::kSheetOverTemperature;
  }
  if (cfg_.has_pressure_sensor) {
    if (FaultCause f = sensor(in.chamber_pressure_kpa, cfg_.pressure_min_kpa, cfg_.pressure_max_kpa);
        f != FaultCause::kNone)
      return f;
  }
  if (cfg_.has_drive_status) {
    const double since = in.drive_updated_s >= 0.0 ? in.drive_updated_s : start_s_;
    if (now_s - since > cfg_.field_device_timeout_s) return FaultCause::kFieldDeviceTimeout;
    if (in.drive_fault) return FaultCause::kDriveFault;
  }
  return FaultCause::kNone;
}

void ControlCore::latch(FaultCause cause, int zone, double now_s) {
  out_.fault_bits |= fault_bit(cause);
  if (out_.state == State::kFault) return;
  out_.fault_cause = cause;
  out_.fault_zone = static_cast<std::int16_t>(zone);
  enter(State::kFault, now_s);
}

void ControlCore::check_interlocks(const Inputs& in, double now_s) {
  int zone = -1;
  if (FaultCause f = present_condition(in, now_s, zone); f != FaultCause::kNone) latch(f, zone, now_s);
  if (is_cycle_state(out_.state)) {
    if (!in.guard_closed) latch(FaultCause::kGuardOpen, -1, now_s);
    if (!in.sheet_clamped) latch(FaultCause::kSheetUnclamped, -1, now_s);
    if (cfg_.host_heartbeat_timeout_s > 0.0 && now_s - heartbeat_seen_s_ > cfg_.host_heartbeat_timeout_s)
      latch(FaultCause::kHeartbeatLost, -1, now_s);
  }
  check_heaters(in, now_s);
}

void ControlCore::check_heaters(const Inputs& in, double now_s) {
  const double dt = kTickPeriodS;
  // Zone loop break and inferred SSR short use the outputs of the previous tick (what the
  // zones actually received while the temperature was measured).
  bool any_on = false;
  for (int z = 0; z < cfg_.zone_count; ++z) any_on = any_on || out_.zone_ssr_on[static_cast<std::size_t>(z)];
  if (any_on) all_off_since_s_ = now_s;
  const bool settled_off = now_s - all_off_since_s_ >= cfg_.ssr_short_settle_s;
  for (int z = 0; z < cfg_.zone_count; ++z) {
    const auto zs = static_cast<std::size_t>(z);
    auto& w = zw_[zs];
    const auto& t = in.zones[zs].temperature_c;
    const bool usable = cfg_.zones[zs].has_temperature_sensor && t.valid && t.updated_s >= 0.0 && sensor_fresh(t, now_s);
    if (!usable) {
      w.lb_start_s = -1.0;
      w.off_min_c = 1e9;
      continue;
    }
    // Loop break: full output with the contactor closed, below the equilibrium band.
    if (out_.heater_contactor && out_.zone_duty[zs] >= cfg_.loop_break_full_duty && t.value < cfg_.loop_break_below_c) {
      if (w.lb_start_s < 0.0 || t.value - w.lb_start_c >= cfg_.loop_break_band_c) {
        w.lb_start_s = now_s;
        w.lb_start_c = t.value;
      } else if (now_s - w.lb_start_s >= cfg_.loop_break_time_s) {
        latch(FaultCause::kLoopBreak, z, now_s);
      }
    } else {
      w.lb_start_s = -1.0;
    }
    // SSR short inferred: every output off for the settle time, and the zone still warming.
    if (settled_off) {
      w.off_min_c = std::min(w.off_min_c, t.value);
      if (t.value - w.off_min_c >= cfg_.ssr_short_rise_c) latch(FaultCause::kSsrShort, z, now_s);
    } else {
      w.off_min_c = 1e9;
    }
  }
  // Sheet runaway while heating toward / holding the forming temperature.
  if ((out_.state == State::kHeat || out_.state == State::kSoak) && cfg_.has_ir_sensor) {
    const auto& s = in.sheet_temperature_c;
    if (!(s.valid && s.updated_s >= 0.0)) return;
    const double band = recipe_.sheet_target_c - cfg_.runaway_hysteresis_c;
    if (!sheet_reached_) {
      if (s.value >= band) {
        sheet_reached_ = true;
        below_error_c_s_ = 0.0;
      } else if (s.value >= gain_ref_c_ + cfg_.runaway_heating_gain_c) {
        gain_ref_c_ = s.value;
        gain_ref_s_ = now_s;
      } else if (now_s - gain_ref_s_ >= cfg_.runaway_check_gain_time_s) {
        latch(FaultCause::kSheetNoRise, -1, now_s);
      }
    } else if (s.value >= band) {
      below_error_c_s_ = 0.0;
    } else {
      below_error_c_s_ += (band - s.value) * dt;
      if (below_error_c_s_ > cfg_.runaway_max_error_c_s) latch(FaultCause::kSheetBelowTarget, -1, now_s);
    }
  }
}

void ControlCore::track_sheet(const Inputs& in) {
  // The sheet counts as formed from the raise on (the mould or the bubble has stretched it),
  // whatever ends the cycle afterwards: Done, abort or fault.
  if (!in.sheet_clamped) sheet_formed_ = false;
  if (in.command == Command::kSheetLoaded && in.sheet_clamped && !is_cycle_state(out_.state)) sheet_formed_ = false;
  out_.sheet_status = !in.sheet_clamped ? hal::kSheetNone : sheet_formed_ ? hal::kSheetFormed : hal::kSheetFresh;
}

void ControlCore::enter(State s, double now_s) {
  out_.state = s;
  state_since_s_ = now_s;
  out_.phase_elapsed_s = 0.0;
  switch (s) {
    case State::kHeat:
      sheet_reached_ = false;
      below_error_c_s_ = 0.0;
      gain_ref_s_ = now_s;
      gain_ref_c_ = 1e9;  // set from the first reading
      loop_integral_ = 0.0;
      loop_output_ = 1.0;
      slot_ = 0;
      break;
    case State::kVacuum:
      vacuum_reached_ = false;
      break;
    case State::kRaise:
      sheet_formed_ = true;
      break;
    default:
      break;
  }
}

void ControlCore::drive_heaters(const Inputs& in, double now_s) {
  (void)now_s;
  if (slot_ == 0) {
    // A new window: compute the zone duties and lay them out under the peak.
    std::array<double, kMaxZones> duty{};
    double scale = 1.0;
    if (recipe_.heater_mode == HeaterMode::kClosedLoopSheet) {
      const double e = recipe_.sheet_target_c - in.sheet_temperature_c.value;
      const double win = cfg_.heater_time_base_s;
      const double trial = cfg_.loop_kp_per_c * e + cfg_.loop_ki_per_c_s * (loop_integral_ + e * win);
      // Anti-windup: integrate only while the output is not pushed further into saturation.
      if ((trial < 1.0 || e < 0.0) && (trial > 0.0 || e > 0.0)) loop_integral_ += e * win;
      loop_output_ = std::clamp(cfg_.loop_kp_per_c * e + cfg_.loop_ki_per_c_s * loop_integral_, 0.0, 1.0);
      scale = loop_output_;
    }
    for (int z = 0; z < cfg_.zone_count; ++z)
      duty[static_cast<std::size_t>(z)] = scale * recipe_.zone_percent[static_cast<std::size_t>(z)] / 100.0;
    out_.heater_power_limited = heaters_.plan(duty);
  }
  double power = 0.0;
  for (int z = 0; z < cfg_.zone_count; ++z) {
    const bool on = heaters_.on(z, slot_);
    out_.zone_ssr_on[static_cast<std::size_t>(z)] = on;
    out_.zone_duty[static_cast<std::size_t>(z)] = heaters_.granted(z);
    if (on) power += cfg_.zones[static_cast<std::size_t>(z)].power_w;
  }
  out_.heat_power_w = power;
  out_.heater_contactor = true;
  slot_ = (slot_ + 1) % heaters_.slots();
}

void ControlCore::ramp_platform(double target_m_s, double dt) {
  const double step = cfg_.platform_accel_m_s2 * dt;
  double v = out_.platform_speed_m_s;
  v = v < target_m_s ? std::min(target_m_s, v + step) : std::max(target_m_s, v - step);
  out_.platform_speed_m_s = v;
  out_.platform_run = v != 0.0;
}

void ControlCore::run_state(const Inputs& in, double now_s) {
  const double elapsed = now_s - state_since_s_;
  const double dt = kTickPeriodS;
  const bool tank = cfg_.has_vacuum_tank && recipe_.use_tank;
  // Every state starts from the idle (safe) actuator set and switches on what it needs;
  // the platform speed carries over only through the moving states.
  const double speed = out_.platform_speed_m_s;
  apply_safe_outputs(out_);
  switch (out_.state) {
    case State::kIdle:
      // A formed sheet never makes the machine Ready again: the operator must take it out
      // (clamp opened, then closed on a fresh sheet) or confirm a fresh one (sheet loaded).
      if (in.sheet_clamped && in.guard_closed && in.platform_bottom_limit && !sheet_formed_) enter(State::kReady, now_s);
      break;
    case State::kReady:
      if (!in.sheet_clamped || !in.guard_closed || !in.platform_bottom_limit) {
        enter(State::kIdle, now_s);
        break;
      }
      if (in.command == Command::kStart) {
        out_.last_recipe_check = check_recipe(in.recipe, cfg_);
        if (out_.last_recipe_check == RecipeCheck::kOk) {
          recipe_ = in.recipe;
          enter(State::kHeat, now_s);
          drive_heaters(in, now_s);
          if (tank) out_.vacuum_pump = true;
        }
      }
      break;
    case State::kHeat: {
      if (gain_ref_c_ > 1e8 && in.sheet_temperature_c.updated_s >= 0.0) gain_ref_c_ = in.sheet_temperature_c.value;
      bool done = false;
      switch (recipe_.heat_end) {
        case HeatEnd::kSheetTemperature: done = in.sheet_temperature_c.value >= recipe_.sheet_target_c; break;
        case HeatEnd::kSagBeam: done = in.sag_beam_broken; break;
        case HeatEnd::kTime: done = elapsed >= recipe_.heat_time_s; break;
      }
      if (done) {
        heat_end_s_ = now_s;
        enter(State::kSoak, now_s);
      } else if (elapsed >= recipe_.heat_timeout_s) {
        latch(FaultCause::kHeatTimeout, -1, now_s);
        break;
      }
      drive_heaters(in, now_s);
      if (tank) out_.vacuum_pump = true;  // charge the reservoir while heating
      break;
    }
    case State::kSoak:
      if (elapsed >= recipe_.soak_s) {
        enter(State::kRaise, now_s);
        ramp_platform(recipe_.raise_speed_m_s, dt);
        if (tank) out_.vacuum_pump = true;
        break;
      }
      drive_heaters(in, now_s);
      if (tank) out_.vacuum_pump = true;
      break;
    case State::kRaise:
      out_.platform_speed_m_s = speed;
      if (tank) out_.vacuum_pump = true;
      if (in.platform_top_limit) {
        out_.platform_speed_m_s = 0.0;
        out_.platform_run = false;
        enter(State::kVacuum, now_s);
        out_.vacuum_pump = out_.vacuum_valve = true;
        out_.vent_valve = false;
        out_.tank_valve = tank;
        break;
      }
      if (elapsed >= platform_move_timeout_s(cfg_, recipe_.raise_speed_m_s)) {
        latch(FaultCause::kPlatformStall, -1, now_s);
        break;
      }
      ramp_platform(recipe_.raise_speed_m_s, dt);
      break;
    case State::kVacuum:
      out_.vacuum_pump = out_.vacuum_valve = true;
      out_.vent_valve = false;
      out_.tank_valve = tank;
      if (cfg_.has_pressure_sensor) {
        if (!vacuum_reached_ && in.chamber_pressure_kpa.value <= recipe_.vacuum_target_kpa) {
          vacuum_reached_ = true;
          vacuum_reached_s_ = now_s;
        }
        if (!vacuum_reached_ && elapsed >= recipe_.vacuum_timeout_s) {
          latch(FaultCause::kVacuumTimeout, -1, now_s);
          break;
        }
        if (vacuum_reached_ && now_s - vacuum_reached_s_ >= recipe_.vacuum_hold_s) enter(State::kCool, now_s);
      } else if (elapsed >= recipe_.vacuum_hold_s) {
        enter(State::kCool, now_s);
      }
      if (out_.state == State::kCool) out_.cooling_fan = true;
      break;
    case State::kCool:
      out_.vacuum_pump = out_.vacuum_valve = true;
      out_.vent_valve = false;
      out_.tank_valve = tank;
      out_.cooling_fan = true;
      if (elapsed >= recipe_.cool_s) {
        apply_safe_outputs(out_);
        enter(State::kRelease, now_s);
        out_.blowoff_valve = recipe_.blowoff_s > 0.0;
      }
      break;
    case State::kRelease: {
      out_.blowoff_valve = elapsed < recipe_.blowoff_s;
      const bool vented = !cfg_.has_pressure_sensor || in.chamber_pressure_kpa.value >= cfg_.vent_done_kpa;
      if (elapsed >= std::max(cfg_.vent_min_s, recipe_.blowoff_s) && vented) {
        out_.blowoff_valve = false;
        enter(State::kLower, now_s);
        ramp_platform(-recipe_.lower_speed_m_s, dt);
      } else if (elapsed >= cfg_.vent_timeout_s + recipe_.blowoff_s) {
        latch(FaultCause::kVentTimeout, -1, now_s);
      }
      break;
    }
    case State::kLower:
      out_.platform_speed_m_s = speed;
      if (in.platform_bottom_limit) {
        out_.platform_speed_m_s = 0.0;
        out_.platform_run = false;
        ++out_.cycle_count;
        enter(State::kDone, now_s);
        break;
      }
      if (elapsed >= platform_move_timeout_s(cfg_, recipe_.lower_speed_m_s)) {
        latch(FaultCause::kPlatformStall, -1, now_s);
        break;
      }
      ramp_platform(-recipe_.lower_speed_m_s, dt);
      break;
    case State::kDone:
      // Back to Idle once the sheet is out, on reset, or when a fresh sheet is confirmed;
      // Ready then needs a fresh sheet (track_sheet).
      if (!in.sheet_clamped || in.command == Command::kReset || in.command == Command::kSheetLoaded)
        enter(State::kIdle, now_s);
      break;
    case State::kAborted:
    case State::kFault:
      break;
  }
}

const Outputs& ControlCore::tick(const Inputs& in, double now_s) {
  if (first_tick_) {
    first_tick_ = false;
    start_s_ = now_s;
    state_since_s_ = now_s;
    heartbeat_seen_s_ = now_s;
    all_off_since_s_ = now_s;
    last_heartbeat_ = in.heartbeat;
  }
  last_tick_s_ = now_s;
  if (in.heartbeat != last_heartbeat_) {
    last_heartbeat_ = in.heartbeat;
    heartbeat_seen_s_ = now_s;
  }
  // A cycle that starts gets a full heartbeat period from its start.
  if (!is_cycle_state(out_.state)) heartbeat_seen_s_ = now_s;

  if (in.command == Command::kAbort && is_cycle_state(out_.state)) enter(State::kAborted, now_s);
  track_sheet(in);
  // Every start request is counted and answered in last_recipe_check, also when refused
  // (the host reads why); Ready checks the recipe below, everything else refuses here.
  if (in.command == Command::kStart) {
    ++out_.start_request_count;
    if (out_.state != State::kReady)
      out_.last_recipe_check = sheet_formed_ && in.sheet_clamped ? RecipeCheck::kSheetFormed : RecipeCheck::kNotReady;
  }
  check_interlocks(in, now_s);
  if (in.command == Command::kReset) {
    if (out_.state == State::kFault) {
      int zone = -1;
      // The guard must be closed again before a guard fault resets; an unclamped sheet may
      // stay unclamped (the operator takes it out).
      const bool guard_ok = in.guard_closed || !(out_.fault_bits & fault_bit(FaultCause::kGuardOpen));
      if (guard_ok && present_condition(in, now_s, zone) == FaultCause::kNone) {
        out_.fault_cause = FaultCause::kNone;
        out_.fault_bits = 0;
        out_.fault_zone = -1;
        enter(State::kIdle, now_s);
      }
    } else if (out_.state == State::kAborted) {
      enter(State::kIdle, now_s);
    }
  }
  run_state(in, now_s);
  if (out_.state == State::kFault || out_.state == State::kAborted) apply_safe_outputs(out_);
  out_.phase_elapsed_s = now_s - state_since_s_;
  return out_;
}

}  // namespace tf::fw
