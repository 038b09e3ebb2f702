// The simulated machine in-process: simulated lines, real-time stepping, its config.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "tf/hal/machine_config.hpp"
#include "tf/hil/error.hpp"
#include "tf/hil/simulated_machine.hpp"

using namespace tf;

TEST(SimulatedMachine, InProcessLinesDriveThePlant) {
  hil::SimulatedMachineOptions o;
  o.lines_over_modbus = false;
  o.temperature_profile = "";
  hil::SimulatedMachine m(o);
  auto cfg = hal::parse_io_config(m.machine_config_json()["io"]);
  ASSERT_TRUE(cfg.ok()) << cfg.error().message;
  EXPECT_EQ(cfg->inputs.at(hal::InputSignal::kEstop).kind, hal::LineConfig::Kind::kSimulated);
  EXPECT_FALSE(cfg->heater_zones[0].temperature_controller.has_value());

  auto contactor = m.output_line(hal::OutputSignal::kHeaterContactor);
  auto ssr = m.zone_ssr_line(3);
  auto clamped = m.input_line(hal::InputSignal::kSheetClamped);
  auto beam = m.input_line(hal::InputSignal::kSagBeam);
  ASSERT_TRUE(contactor->write(true).ok());
  ASSERT_TRUE(ssr->write(true).ok());
  for (int i = 0; i < 1000; ++i) m.step(0.01);
  EXPECT_DOUBLE_EQ(m.inputs().zone_drive[3], 1.0);
  EXPECT_DOUBLE_EQ(m.inputs().zone_drive[0], 0.0);
  EXPECT_GT(m.state().element_c[3], 100.0);
  EXPECT_DOUBLE_EQ(m.state().element_c[0], 25.0);
  EXPECT_FALSE(*clamped->read());
  m.set_sheet_clamped(true);
  EXPECT_TRUE(*clamped->read());
  EXPECT_FALSE(*beam->read());
  EXPECT_THROW(m.zone_ssr_line(4), hil::HilError);
  EXPECT_THROW(m.set_fault("nonsense"), hil::HilError);
  auto estop = m.input_line(hal::InputSignal::kEstop);
  m.set_fault("estop");
  EXPECT_TRUE(*estop->read());
  m.clear_faults();
  EXPECT_FALSE(*estop->read());
}

TEST(SimulatedMachine, RealTimeFollowsTheSpeedFactor) {
  hil::SimulatedMachine m;
  m.start_realtime(20.0, 0.001);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  m.stop_realtime();
  // 0.5 s wall at x20 = 10 s simulated (the thread starts a little late, never runs ahead).
  EXPECT_GT(m.time_s(), 8.0);
  EXPECT_LT(m.time_s(), 10.5);
  EXPECT_THROW(m.start_realtime(0.0), hil::HilError);
}

TEST(SimulatedMachine, BadOptionsAreRefused) {
  hil::SimulatedMachineOptions o;
  o.temperature_profile = "eurotherm";
  EXPECT_THROW(hil::SimulatedMachine{o}, hil::HilError);
  o = {};
  o.transport = hil::SimulatedMachineOptions::Transport::kRtu;  // no pty path
  EXPECT_THROW(hil::SimulatedMachine{o}, hil::HilError);
  o = {};
  o.tcp_host = "not-an-address";
  EXPECT_THROW(hil::SimulatedMachine{o}, hil::HilError);
}
