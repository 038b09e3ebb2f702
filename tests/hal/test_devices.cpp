// Field-device drivers against an in-test libmodbus server holding the device's registers at
// the addresses the manuals give (written here as literals, so a wrong profile row fails).
#include <gtest/gtest.h>

#include <atomic>

#include "modbus_test_server.hpp"
#include "tf/hal/devices/analog_input.hpp"
#include "tf/hal/devices/platform_drive.hpp"
#include "tf/hal/devices/temperature_controller.hpp"
#include "tf/hal/modbus_lines.hpp"

using namespace tf::hal;
using tf::hal::test::TestModbusServer;
using Req = TestModbusServer::Request;

namespace {
ModbusTiming fast() { return {0.2, 0.05, 1}; }
std::uint16_t s16(int v) { return static_cast<std::uint16_t>(static_cast<std::int16_t>(v)); }
}  // namespace

TEST(OmronE5cc, ReadsPvSpMvCurrentAndStatusBitsScaled) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  srv->set_holding(0x2000, 0x03E8);  // H175's example frame: 100.0 °C
  srv->set_holding(0x2001, (1u << 10) | (1u << 3) | (1u << 8));  // HB, HS, output on
  srv->set_holding(0x2002, 1505);    // SP 150.5
  srv->set_holding(0x2003, 123);     // 12.3 A
  srv->set_holding(0x2004, s16(-50));  // MV −5.0 %
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  TemperatureController tc(bus, 1, omron_e5cc_profile(), "zone1");

  auto pv = tc.read_pv_c();
  ASSERT_TRUE(pv) << pv.error().message;
  EXPECT_DOUBLE_EQ(*pv, 100.0);
  auto all = tc.read_all();
  ASSERT_TRUE(all) << all.error().message;
  EXPECT_DOUBLE_EQ(all->pv_c, 100.0);
  EXPECT_DOUBLE_EQ(all->setpoint_c, 150.5);
  EXPECT_DOUBLE_EQ(all->heater_current_a, 12.3);
  EXPECT_DOUBLE_EQ(all->mv_percent, -5.0);
  EXPECT_TRUE(all->status.heater_burnout);
  EXPECT_TRUE(all->status.ssr_short);
  EXPECT_TRUE(all->status.output_on);
  EXPECT_FALSE(all->status.input_error);
  EXPECT_TRUE(all->status.any_fault());
  // read_all is one block read of 2000h–2004h.
  const auto reqs = srv->requests();
  ASSERT_EQ(reqs.size(), 2u);
  EXPECT_EQ(reqs[1].function, 3);
  EXPECT_EQ(reqs[1].address, 0x2000);
  EXPECT_EQ(reqs[1].value, 5);

  srv->set_holding(0x2000, s16(-123));  // negative PV, two's complement
  srv->set_holding(0x2001, 1u << 6);    // input error only
  auto neg = tc.read_pv_c();
  ASSERT_TRUE(neg);
  EXPECT_DOUBLE_EQ(*neg, -12.3);
  auto st = tc.read_status();
  ASSERT_TRUE(st);
  EXPECT_TRUE(st->input_error);
  EXPECT_FALSE(st->heater_burnout);
}

TEST(OmronE5cc, SetpointWriteFollowsTheManualsSequenceAndRedoesItAfterAPowerCycle) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  // The device refuses writes until "communications writing ON" (H175).
  auto writing_on = std::make_shared<std::atomic<bool>>(false);
  srv->set_filter([writing_on](const Req& q) {
    if (q.function == 6 && q.address == 0x0000) {
      if (q.value == 0x0001) *writing_on = true;
      return 0;
    }
    if ((q.function == 6 || q.function == 16) && !*writing_on) return 4;
    return 0;
  });
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  TemperatureController tc(bus, 1, omron_e5cc_profile(), "zone1");
  auto w = tc.write_setpoint_c(180.5);
  ASSERT_TRUE(w) << w.error().message;
  EXPECT_EQ(srv->holding(0x2103), 1805);
  auto reqs = srv->requests();
  ASSERT_EQ(reqs.size(), 3u);
  EXPECT_EQ(reqs[0].function, 6);
  EXPECT_EQ(reqs[0].address, 0x0000);
  EXPECT_EQ(reqs[0].value, 0x0001);  // communications writing ON
  EXPECT_EQ(reqs[1].address, 0x0000);
  EXPECT_EQ(reqs[1].value, 0x0401);  // RAM write mode
  EXPECT_EQ(reqs[2].address, 0x2103);
  EXPECT_EQ(reqs[2].value, 1805);

  // Frequent SP changes: no more operation commands.
  srv->clear_requests();
  ASSERT_TRUE(tc.write_setpoint_c(181.0));
  ASSERT_EQ(srv->requests().size(), 1u);

  // Power cycle: writing is OFF again; the driver sees the refusal and redoes the sequence.
  *writing_on = false;
  srv->clear_requests();
  auto w2 = tc.write_setpoint_c(90.0);
  ASSERT_TRUE(w2) << w2.error().message;
  EXPECT_EQ(srv->holding(0x2103), 900);
  reqs = srv->requests();
  ASSERT_EQ(reqs.size(), 4u);  // refused SP, ON, RAM mode, SP
  EXPECT_EQ(reqs[1].value, 0x0001);
  EXPECT_EQ(reqs[2].value, 0x0401);

  srv->clear_requests();
  ASSERT_TRUE(tc.set_running(false));
  ASSERT_TRUE(tc.set_running(true));
  reqs = srv->requests();
  ASSERT_EQ(reqs.size(), 2u);
  EXPECT_EQ(reqs[0].value, 0x0101);  // stop
  EXPECT_EQ(reqs[1].value, 0x0100);  // run

  // Out of the register's range: refused before the wire, naming the item.
  srv->clear_requests();
  auto bad = tc.write_setpoint_c(5000.0);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, HalError::Code::kInvalidArgument);
  EXPECT_NE(bad.error().message.find("sp_write"), std::string::npos) << bad.error().message;
  EXPECT_TRUE(srv->requests().empty());
}

TEST(OmronE5cc, ProfileMarksTheIndirectSetpointAddressVerify) {
  const auto& p = omron_e5cc_profile();
  EXPECT_TRUE(p.sp_write.verify);
  EXPECT_FALSE(p.pv.verify);
  for (const auto* row : p.rows())
    if (row->present) {
      EXPECT_FALSE(row->source.empty()) << row->name;
    }
}

TEST(AutonicsTk, DecimalPointScalesPvAndSvAndRunStopIsCoilZero) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  srv->set_input(0x03E8, 1234);  // PV counts
  srv->set_input(0x03E9, 1);     // one decimal
  srv->set_input(0x03EB, 2000);  // SV 200.0
  srv->set_input(0x03EC, 455);   // MV 45.5 %
  srv->set_input(0x03EE, (1u << 3) | (1u << 9));  // OUT1 on, AL1
  srv->set_input(0x03EF, 87);    // 8.7 A
  // The TK serves only its documented input registers: a read covering 03EAh or 03EDh is
  // answered with exception 02, as the device does.
  srv->set_filter([](const Req& q) {
    if (q.function != 4) return 0;
    for (int a = q.address; a < q.address + q.value; ++a)
      if (a == 0x03EA || a == 0x03ED || a < 0x03E8 || a > 0x03EF) return 2;
    return 0;
  });
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  TemperatureController tc(bus, 3, autonics_tk_profile(), "zone2");
  auto all = tc.read_all();
  ASSERT_TRUE(all) << all.error().message;
  EXPECT_DOUBLE_EQ(all->pv_c, 123.4);
  EXPECT_DOUBLE_EQ(all->setpoint_c, 200.0);
  EXPECT_DOUBLE_EQ(all->mv_percent, 45.5);
  EXPECT_DOUBLE_EQ(all->heater_current_a, 8.7);
  EXPECT_TRUE(all->status.output_on);
  EXPECT_TRUE(all->status.alarm1);
  EXPECT_FALSE(all->status.heater_burnout);  // TK does not report it
  EXPECT_EQ(srv->requests().back().function, 4);  // FC 04 input registers

  // SV write with one decimal: 215.5 °C -> 2155 at holding 0000h, plain FC 06.
  srv->clear_requests();
  ASSERT_TRUE(tc.write_setpoint_c(215.5));
  EXPECT_EQ(srv->holding(0x0000), 2155);
  // No decimal point any more: counts are whole degrees.
  srv->set_input(0x03E9, 0);
  TemperatureController tc0(bus, 3, autonics_tk_profile(), "zone2");
  auto pv0 = tc0.read_pv_c();
  ASSERT_TRUE(pv0);
  EXPECT_DOUBLE_EQ(*pv0, 1234.0);

  ASSERT_TRUE(tc.set_running(false));
  EXPECT_TRUE(srv->coil(0));  // 1 = stop
  ASSERT_TRUE(tc.set_running(true));
  EXPECT_FALSE(srv->coil(0));

  srv->set_input(0x03E9, 7);  // not a decimal-point value
  TemperatureController tc7(bus, 3, autonics_tk_profile(), "zone2");
  auto bad = tc7.read_pv_c();
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, HalError::Code::kBadResponse);
}

TEST(DeltaVfd, CommandWordFrequencyAndStatus) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  PlatformDrive drive(bus, 10, delta_vfd_el_profile(), "platform");
  ASSERT_TRUE(drive.set_frequency_hz(12.34));
  EXPECT_EQ(srv->holding(0x2001), 1234);
  ASSERT_TRUE(drive.run(DriveDirection::kForward));
  EXPECT_EQ(srv->holding(0x2000), 0x0012);
  ASSERT_TRUE(drive.run(DriveDirection::kReverse));
  EXPECT_EQ(srv->holding(0x2000), 0x0022);
  ASSERT_TRUE(drive.stop());
  EXPECT_EQ(srv->holding(0x2000), 0x0001);
  ASSERT_TRUE(drive.reset_fault());
  EXPECT_EQ(srv->holding(0x2002), 0x0002);

  srv->set_holding(0x2101, 0x0003 | 0x0018);  // running, reverse
  srv->set_holding(0x2100, 0x0300 | 14);      // warning byte high, fault 14 low
  srv->set_holding(0x2103, 4321);
  srv->set_holding(0x2104, 25);
  auto st = drive.read_status();
  ASSERT_TRUE(st) << st.error().message;
  EXPECT_TRUE(st->running);
  EXPECT_EQ(st->direction, DriveDirection::kReverse);
  EXPECT_TRUE(st->faulted);
  EXPECT_EQ(st->fault_code, 14);
  EXPECT_DOUBLE_EQ(st->output_frequency_hz, 43.21);
  EXPECT_DOUBLE_EQ(st->output_current_a, 2.5);

  srv->set_holding(0x2101, 0x0002);  // standby: not running
  srv->set_holding(0x2100, 0);
  st = drive.read_status();
  ASSERT_TRUE(st);
  EXPECT_FALSE(st->running);
  EXPECT_FALSE(st->faulted);
  EXPECT_EQ(st->direction, DriveDirection::kForward);

  srv->clear_requests();
  auto over = drive.set_frequency_hz(60.0);  // profile max 50 Hz
  ASSERT_FALSE(over);
  EXPECT_EQ(over.error().code, HalError::Code::kInvalidArgument);
  auto neg = drive.set_frequency_hz(-1.0);
  ASSERT_FALSE(neg);
  EXPECT_TRUE(srv->requests().empty());
}

TEST(AnalogInputs, PressureGaugeAndAbsoluteAndRangeCheck) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  srv->set_input(0, s16(-8500));  // −85.00 kPa in 0.01 kPa counts
  PressureSensor gauge(bus, 20, example_vacuum_transducer_spec(), PressureReference::kGauge, "vacuum");
  auto p = gauge.read_gauge_pa();
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_NEAR(*p, -85000.0, 1e-6);

  AnalogInputSpec abs_spec;
  abs_spec.value = {"pressure", RegisterTable::kHoldingRegister, 5, 0.1, false, "mbar", RegisterAccess::kRead, "test", false, true};
  abs_spec.min_valid = 0;
  abs_spec.max_valid = 1100;
  srv->set_holding(5, 1500);  // 150.0 mbar absolute = 15 kPa
  PressureSensor absolute(bus, 20, abs_spec, PressureReference::kAbsolute, "vacuum_abs", 101325.0);
  auto pa = absolute.read_gauge_pa();
  ASSERT_TRUE(pa);
  EXPECT_NEAR(*pa, 15000.0 - 101325.0, 1e-6);

  srv->set_input(0, s16(-20000));  // −200 kPa: below the valid range (broken loop)
  auto broken = gauge.read_gauge_pa();
  ASSERT_FALSE(broken);
  EXPECT_EQ(broken.error().code, HalError::Code::kBadResponse);
  EXPECT_NE(broken.error().message.find("valid range"), std::string::npos) << broken.error().message;
}

TEST(AnalogInputs, IrSensorInCelsiusAndKelvin) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  srv->set_input(0, 1625);  // 162.5 °C
  IrTemperatureSensor ir(bus, 21, example_ir_sensor_spec(), "sheet_ir");
  auto t = ir.read_temperature_c();
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_DOUBLE_EQ(*t, 162.5);

  AnalogInputSpec k;
  k.value = {"temperature", RegisterTable::kInputRegister, 1, 0.01, false, "K", RegisterAccess::kRead, "test", false, true};
  srv->set_input(1, 43565);  // 435.65 K = 162.5 °C
  IrTemperatureSensor irk(bus, 21, k, "sheet_ir_k");
  auto tk = irk.read_temperature_c();
  ASSERT_TRUE(tk);
  EXPECT_NEAR(*tk, 162.5, 1e-9);
}

TEST(ModbusLines, CoilsDiscreteInputsAndRegisterBits) {
  auto srv = TestModbusServer::tcp();
  ASSERT_TRUE(srv);
  ModbusTcpClient bus({"127.0.0.1", srv->port()}, fast());
  srv->set_discrete(4, true);
  ModbusDigitalInput guard(bus, {"io", 1, RegisterTable::kDiscreteInput, 4, -1, false}, "guard_closed");
  auto g = guard.read();
  ASSERT_TRUE(g);
  EXPECT_TRUE(*g);
  ModbusDigitalInput estop(bus, {"io", 1, RegisterTable::kDiscreteInput, 4, -1, true}, "estop");  // NC contact
  auto e = estop.read();
  ASSERT_TRUE(e);
  EXPECT_FALSE(*e);

  srv->set_holding(0x30, 0x0100);
  ModbusDigitalInput bit8(bus, {"io", 1, RegisterTable::kHoldingRegister, 0x30, 8, false}, "sag_beam");
  auto b = bit8.read();
  ASSERT_TRUE(b);
  EXPECT_TRUE(*b);

  ModbusDigitalOutput pump(bus, {"io", 1, RegisterTable::kCoil, 9, -1, false}, "vacuum_pump");
  ASSERT_TRUE(pump.write(true));
  EXPECT_TRUE(srv->coil(9));
  ModbusDigitalOutput fan(bus, {"io", 1, RegisterTable::kHoldingRegister, 0x31, 3, false}, "cooling_fan");
  srv->set_holding(0x31, 0x8001);
  ASSERT_TRUE(fan.write(true));
  EXPECT_EQ(srv->holding(0x31), 0x8009);  // other bits kept
  ASSERT_TRUE(fan.write(false));
  EXPECT_EQ(srv->holding(0x31), 0x8001);
}
