// The libmodbus client against real libmodbus servers: loopback TCP and RTU over a socat pty
// pair. Checks values, error codes and messages, retries and reconnects after faults.
#include <gtest/gtest.h>

#include <array>
#include <thread>

#include "modbus_test_server.hpp"
#include "tf/hal/modbus_client.hpp"

using namespace tf::hal;
using tf::hal::test::SocatPair;
using tf::hal::test::TempDir;
using tf::hal::test::TestModbusServer;

namespace {

ModbusTiming fast_timing(int retries = 1) {
  ModbusTiming t;
  t.response_timeout_s = 0.1;
  t.byte_timeout_s = 0.05;
  t.retries = retries;
  return t;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(ModbusTcpClient, ReadsAndWritesEveryTable) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  server->set_holding(0x2000, 0x03E8);
  server->set_holding(0x2001, 0xBEEF);
  server->set_input(0x03E8, 1234);
  server->set_coil(3, true);
  server->set_discrete(5, true);

  ModbusTcpClient c({"127.0.0.1", server->port()}, fast_timing());
  std::array<std::uint16_t, 2> regs{};
  ASSERT_TRUE(c.read_holding_registers(1, 0x2000, regs, "test"));
  EXPECT_EQ(regs[0], 0x03E8);
  EXPECT_EQ(regs[1], 0xBEEF);
  auto in = c.read_input_register(1, 0x03E8);
  ASSERT_TRUE(in);
  EXPECT_EQ(*in, 1234);
  std::array<std::uint8_t, 3> bits{};
  ASSERT_TRUE(c.read_coils(1, 2, bits));
  EXPECT_EQ(bits[0], 0);
  EXPECT_EQ(bits[1], 1);
  EXPECT_EQ(bits[2], 0);
  auto di = c.read_discrete_input(1, 5);
  ASSERT_TRUE(di);
  EXPECT_TRUE(*di);

  ASSERT_TRUE(c.write_register(1, 0x2103, 1505));
  EXPECT_EQ(server->holding(0x2103), 1505);
  const std::array<std::uint16_t, 3> vals{7, 8, 9};
  ASSERT_TRUE(c.write_registers(1, 0x10, vals));
  EXPECT_EQ(server->holding(0x10), 7);
  EXPECT_EQ(server->holding(0x12), 9);
  ASSERT_TRUE(c.write_coil(1, 7, true));
  EXPECT_TRUE(server->coil(7));
  ASSERT_TRUE(c.write_coil(1, 7, false));
  EXPECT_FALSE(server->coil(7));

  // The unit id travels with each request.
  ASSERT_TRUE(c.read_holding_register(17, 0x2000));
  EXPECT_EQ(server->requests().back().unit, 17);
  EXPECT_EQ(c.stats().failures, 0u);
}

TEST(ModbusTcpClient, ExceptionResponseIsAnErrorNamingTheItemAndIsNotRetried) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  ModbusTcpClient c({"127.0.0.1", server->port()}, fast_timing(2));
  // Beyond the server's table: exception 2 (illegal data address).
  auto r = c.read_holding_register(1, 0x3000, "E5CC zone1 PV");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kBadResponse);
  EXPECT_TRUE(contains(r.error().message, "E5CC zone1 PV")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "0x3000")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "exception 2")) << r.error().message;
  EXPECT_EQ(c.stats().retries, 0u);
  EXPECT_EQ(server->requests().size(), 1u);

  // A filter's refusal (exception 4, device failure) comes through the same way.
  server->set_filter([](const TestModbusServer::Request& q) { return q.function == 6 ? 4 : 0; });
  auto w = c.write_register(1, 0x10, 1);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().code, HalError::Code::kBadResponse);
  EXPECT_TRUE(contains(w.error().message, "exception 4")) << w.error().message;
}

TEST(ModbusTcpClient, SilentServerTimesOutAfterRetriesThenRecovers) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  server->set_holding(1, 42);
  ModbusTcpClient c({"127.0.0.1", server->port()}, fast_timing(2));
  ASSERT_TRUE(c.read_holding_register(1, 1));

  server->set_mode(TestModbusServer::Mode::kSilent);
  server->clear_requests();
  const auto t0 = std::chrono::steady_clock::now();
  auto r = c.read_holding_register(1, 1, "vacuum PV");
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kTimeout);
  EXPECT_TRUE(contains(r.error().message, "timeout after 100 ms")) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "3 attempts")) << r.error().message;
  EXPECT_EQ(server->requests().size(), 3u);  // 1 + 2 retries reached the server
  EXPECT_EQ(c.stats().retries, 2u);
  EXPECT_GE(dt, 0.29);
  EXPECT_LT(dt, 2.0);

  server->set_mode(TestModbusServer::Mode::kNormal);
  auto ok = c.read_holding_register(1, 1);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(*ok, 42);
  EXPECT_GE(c.stats().reconnects, 1u);  // a timed-out TCP link is dropped and reopened
}

TEST(ModbusTcpClient, ServerGoneIsDisconnectedAndComingBackReconnects) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  const int port = server->port();
  ModbusTcpClient c({"127.0.0.1", port}, fast_timing(1));
  server->set_holding(2, 5);
  ASSERT_TRUE(c.read_holding_register(1, 2));

  server.reset();  // device powered off: connection closed, nothing listening
  auto r = c.read_holding_register(1, 2, "drive status");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kDisconnected) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "drive status")) << r.error().message;

  server = TestModbusServer::tcp(port);  // back on the same port
  ASSERT_TRUE(server);
  server->set_holding(2, 6);
  auto ok = c.read_holding_register(1, 2);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(*ok, 6);
  EXPECT_GE(c.stats().reconnects, 1u);
}

TEST(ModbusTcpClient, GarbageAnswerIsBadResponseAndTheLinkRecovers) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  server->set_holding(0, 11);
  server->set_holding(1, 12);
  ModbusTcpClient c({"127.0.0.1", server->port()}, fast_timing(1));
  server->set_mode(TestModbusServer::Mode::kGarbage);
  std::array<std::uint16_t, 2> regs{};
  auto r = c.read_holding_registers(1, 0, regs, "IR sensor");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kBadResponse) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "invalid response")) << r.error().message;
  server->set_mode(TestModbusServer::Mode::kNormal);
  ASSERT_TRUE(c.read_holding_registers(1, 0, regs));
  EXPECT_EQ(regs[1], 12);
}

TEST(ModbusTcpClient, NothingListeningIsDisconnected) {
  ModbusTcpClient c({"127.0.0.1", tf::hal::test::unused_tcp_port()}, fast_timing(0));
  auto r = c.read_coil(1, 0, "estop");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kDisconnected);
  EXPECT_TRUE(contains(r.error().message, "cannot connect")) << r.error().message;
}

TEST(ModbusTcpClient, BadArgumentsAreRefusedBeforeTheWire) {
  auto server = TestModbusServer::tcp();
  ASSERT_TRUE(server);
  ModbusTcpClient c({"127.0.0.1", server->port()}, fast_timing());
  std::vector<std::uint16_t> big(126);
  auto r1 = c.read_holding_registers(1, 0, big);
  ASSERT_FALSE(r1);
  EXPECT_EQ(r1.error().code, HalError::Code::kInvalidArgument);
  auto r2 = c.read_holding_registers(1, 0, std::span<std::uint16_t>());
  ASSERT_FALSE(r2);
  EXPECT_EQ(r2.error().code, HalError::Code::kInvalidArgument);
  auto r3 = c.read_holding_register(300, 0);
  ASSERT_FALSE(r3);
  EXPECT_EQ(r3.error().code, HalError::Code::kInvalidArgument);
  EXPECT_TRUE(server->requests().empty());
}

class ModbusRtu : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!SocatPair::available()) GTEST_SKIP() << "socat is not installed (Debian package socat): RTU tests skipped";
    pair_ = std::make_unique<SocatPair>(dir_.path());
    ASSERT_TRUE(pair_->ok()) << "socat did not create the pty pair";
    server_ = TestModbusServer::rtu(pair_->a(), 7);
    ASSERT_TRUE(server_) << "libmodbus RTU server could not open " << pair_->a();
  }
  ModbusRtuConfig config() const { return {pair_->b(), 115200, 'N', 8, 1}; }

  TempDir dir_;
  std::unique_ptr<SocatPair> pair_;
  std::unique_ptr<TestModbusServer> server_;
};

TEST_F(ModbusRtu, ReadsWritesAndExceptions) {
  server_->set_holding(0x2000, 0x03E8);
  server_->set_input(0x03EE, 0x0008);
  ModbusRtuClient c(config(), fast_timing());
  auto pv = c.read_holding_register(7, 0x2000, "E5CC PV");
  ASSERT_TRUE(pv) << pv.error().message;
  EXPECT_EQ(*pv, 0x03E8);
  auto st = c.read_input_register(7, 0x03EE);
  ASSERT_TRUE(st);
  EXPECT_EQ(*st, 0x0008);
  ASSERT_TRUE(c.write_register(7, 0x2103, 2000));
  EXPECT_EQ(server_->holding(0x2103), 2000);
  ASSERT_TRUE(c.write_coil(7, 0, true));
  EXPECT_TRUE(server_->coil(0));
  auto ex = c.read_input_register(7, 0x0500, "TK PV");
  ASSERT_FALSE(ex);
  EXPECT_EQ(ex.error().code, HalError::Code::kBadResponse);
  EXPECT_TRUE(contains(ex.error().message, "exception 2")) << ex.error().message;
  EXPECT_TRUE(contains(ex.error().message, "rtu ")) << ex.error().message;
}

TEST_F(ModbusRtu, UnitNotOnTheBusTimesOut) {
  // Only the unit-id check: libmodbus's RTU server, having ignored a frame for another unit,
  // takes the next frame for that unit's answer, so recovery is not asserted against it.
  ModbusRtuClient c(config(), fast_timing(0));
  auto r = c.read_holding_register(8, 0, "zone2 PV");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kTimeout) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "unit 8")) << r.error().message;
  EXPECT_EQ(server_->requests().size(), 0u);  // the server saw no request for itself
}

TEST_F(ModbusRtu, SilenceAndGarbageThenRecovery) {
  server_->set_holding(3, 33);
  ModbusRtuClient c(config(), fast_timing(1));
  server_->set_mode(TestModbusServer::Mode::kSilent);
  auto t = c.read_holding_register(7, 3, "drive status");
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().code, HalError::Code::kTimeout);
  server_->set_mode(TestModbusServer::Mode::kGarbage);
  auto g = c.read_holding_register(7, 3, "drive status");
  ASSERT_FALSE(g);
  EXPECT_EQ(g.error().code, HalError::Code::kBadResponse) << g.error().message;
  server_->set_mode(TestModbusServer::Mode::kNormal);
  auto ok = c.read_holding_register(7, 3);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(*ok, 33);
}

TEST(ModbusRtuClient, MissingDeviceIsNotFound) {
  ModbusRtuClient c({"/dev/ttyTF-no-such-adapter", 9600, 'E', 8, 1}, fast_timing(0));
  auto r = c.read_holding_register(1, 0x2000, "E5CC zone1 PV");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kNotFound) << r.error().message;
  EXPECT_TRUE(contains(r.error().message, "/dev/ttyTF-no-such-adapter")) << r.error().message;
}
