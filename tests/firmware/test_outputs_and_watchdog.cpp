// Outputs that cannot outlive the controller: the watchdog is fed only while the loop is
// healthy (a mock watchdog stands for /dev/watchdog), and line writes go off before on.
#include <gtest/gtest.h>

#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fw_fake_machine.hpp"
#include "tf/fw/controller_runtime.hpp"
#include "tf/fw/machine_io_hal.hpp"
#include "tf/hal/watchdog.hpp"
#include "tf/hil/simulated_machine.hpp"

using namespace tf::fw;
namespace hal = tf::hal;

namespace {

class MockWatchdog final : public hal::Watchdog {
 public:
  hal::Result<void> feed() override {
    ++feeds;
    return hal::ok();
  }
  void disarm() override { disarmed = true; }
  double timeout_s() const override { return 1.0; }
  int feeds = 0;
  bool disarmed = false;
};

// A machine whose output writes can be made to fail.
class FlakyMachine final : public MachineIo {
 public:
  void read_inputs(Inputs& in, double now_s) override { fake.read_inputs(in, now_s); }
  bool write_outputs(const Outputs& out) override { return fake.write_outputs(out) && !fail; }
  tf::fw::testing::FakeMachine fake;
  bool fail = false;
};

}  // namespace

TEST(Watchdog, FedEveryHealthyTickAndNeverWhenWritesFailOrTheLoopStalls) {
  FirmwareConfig cfg;
  cfg.zone_count = 4;
  cfg.heater_peak_power_w = 4000;
  FlakyMachine machine;
  HostMailbox mb;
  hal::ManualClock clock(0.0);
  ControllerRuntime rt(cfg, machine, mb, clock);
  MockWatchdog wd;
  rt.set_watchdog(&wd, 0.1);
  for (int i = 0; i < 50; ++i) {
    clock.set(i * kTickPeriodS);
    rt.tick_once();
  }
  EXPECT_EQ(wd.feeds, 50);
  EXPECT_EQ(mb.latest().watchdog_feeds, 50u);
  // Output writes fail: no feed (the core faults on the next tick, the watchdog resets the
  // board if the writes never recover).
  machine.fail = true;
  for (int i = 50; i < 60; ++i) {
    clock.set(i * kTickPeriodS);
    rt.tick_once();
  }
  EXPECT_EQ(wd.feeds, 50);
  machine.fail = false;
  // A stalled loop: the tick after a 0.5 s gap is not a healthy one; the next is.
  clock.set(60 * kTickPeriodS + 0.5);
  rt.tick_once();
  EXPECT_EQ(wd.feeds, 50);
  clock.set(61 * kTickPeriodS + 0.5);
  rt.tick_once();
  EXPECT_EQ(wd.feeds, 51);
  EXPECT_FALSE(wd.disarmed);
}

TEST(Watchdog, LinuxDeviceErrorsNameTheDevice) {
  auto wd = hal::open_linux_watchdog("/nonexistent/watchdog", 2.0);
  ASSERT_FALSE(wd);
  EXPECT_NE(wd.error().message.find("/nonexistent/watchdog"), std::string::npos) << wd.error().message;
}

namespace {
struct WriteLog {
  std::mutex m;
  std::vector<std::pair<std::string, bool>> writes;
};
class LoggedLine final : public hal::DigitalOutput {
 public:
  LoggedLine(WriteLog& log, std::string name) : log_(log), name_(std::move(name)) {}
  hal::Result<void> write(bool on) override {
    std::lock_guard lock(log_.m);
    log_.writes.emplace_back(name_, on);
    return hal::ok();
  }

 private:
  WriteLog& log_;
  std::string name_;
};
}  // namespace

// Every write that brings a line to its safe value comes before any write that takes one
// away from it, in every tick of a whole cycle's outputs.
TEST(OutputOrder, OffBeforeOnInEveryWrite) {
  tf::hil::SimulatedMachineOptions mo;
  mo.lines_over_modbus = false;
  tf::hil::SimulatedMachine sim(mo);
  auto io = hal::parse_io_config(sim.machine_config_json().at("io"));
  ASSERT_TRUE(io) << io.error().message;
  FirmwareConfig cfg = parse_firmware_config(sim.machine_config_json().at("firmware"), "test");
  apply_io_equipment(cfg, *io, "test");
  WriteLog log;
  SimulatedLineProvider lines;
  lines.input = [&](hal::InputSignal s) { return sim.input_line(s); };
  lines.output = [&](hal::OutputSignal s) {
    return std::unique_ptr<hal::DigitalOutput>(new LoggedLine(log, std::string(hal::to_string(s))));
  };
  lines.zone_ssr = [&](int z) { return std::unique_ptr<hal::DigitalOutput>(new LoggedLine(log, "ssr" + std::to_string(z))); };
  hal::ManualClock clock(0.0);
  HalMachineIo mio(*io, cfg, clock, &lines);
  Outputs safe;
  apply_safe_outputs(safe);
  auto safe_value = [&](const std::string& name) {
    if (name == "vent_valve") return true;
    return false;
  };
  // A sequence of output sets as the cycle switches them: heat (zones staggered), vacuum
  // from the tank (tank valve, then the pump valve), release (vent opens as the pump stops).
  std::vector<Outputs> seq;
  Outputs o = safe;
  o.heater_contactor = true;
  o.zone_ssr_on[0] = o.zone_ssr_on[1] = true;
  seq.push_back(o);
  o.zone_ssr_on[0] = false;
  o.zone_ssr_on[2] = true;  // zone 1 hands its slot to zone 3
  seq.push_back(o);
  o = safe;
  o.vent_valve = false;
  o.tank_valve = true;
  seq.push_back(o);
  o.tank_valve = false;
  o.vacuum_valve = o.vacuum_pump = true;
  seq.push_back(o);
  o = safe;  // release
  seq.push_back(o);
  int checked = 0;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    clock.set(2.0 * static_cast<double>(k));  // past the 1 s refresh: every line is written
    {
      std::lock_guard lock(log.m);
      log.writes.clear();
    }
    ASSERT_TRUE(mio.write_outputs(seq[k]));
    std::lock_guard lock(log.m);
    bool seen_unsafe = false;
    for (const auto& [name, on] : log.writes) {
      const bool to_safe = on == safe_value(name);
      if (!to_safe) seen_unsafe = true;
      EXPECT_FALSE(seen_unsafe && to_safe) << "step " << k << ": " << name << " went safe after a line went on";
      ++checked;
    }
  }
  EXPECT_GT(checked, 20);
}
