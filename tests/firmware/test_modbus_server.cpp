// The controller's Modbus server with a real libmodbus client and raw sockets: reads,
// validated writes, exceptions, start only from Ready, and a bounded random test of
// malformed/hostile frames that must never crash the controller or change an output.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <random>
#include <atomic>
#include <vector>
#include <thread>

#include <modbus/modbus.h>

#include "fw_fake_machine.hpp"
#include "tf/fw/controller_runtime.hpp"
#include "tf/fw/modbus_server.hpp"
#include "tf/hal/controller_register_map.hpp"

using namespace tf::fw;
using tf::fw::testing::FakeMachine;
namespace hal = tf::hal;

namespace {

FirmwareConfig server_config() {
  FirmwareConfig c;
  c.zone_count = 4;
  c.heater_peak_power_w = 3000;
  c.has_vacuum_tank = false;
  c.has_blowoff = false;
  return c;
}

struct Controller {
  Controller() : mb(Recipe{}), rt(cfg, machine, mb, clock) {
    Recipe r;
    r.zone_percent = {50, 50, 50, 50};
    r.use_tank = false;
    mb.stage_recipe(r);
    rt.set_self_heartbeat(true);
    rt.start();
    server = ControllerModbusServer::start_tcp(mb, cfg, "127.0.0.1", 0);
  }
  ~Controller() {
    server->stop();
    rt.stop();
  }
  State state() const { return mb.latest().out.state; }
  bool wait_state(State s, double timeout_s = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      if (state() == s) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
  FirmwareConfig cfg = server_config();
  FakeMachine machine;
  HostMailbox mb;
  tf::hal::SteadyClock clock;
  ControllerRuntime rt;
  std::unique_ptr<ControllerModbusServer> server;
};

struct Client {
  explicit Client(int port) : ctx(modbus_new_tcp("127.0.0.1", port)) {
    modbus_set_response_timeout(ctx, 1, 0);
    if (modbus_connect(ctx) != 0) ADD_FAILURE() << "connect: " << modbus_strerror(errno);
  }
  ~Client() {
    modbus_close(ctx);
    modbus_free(ctx);
  }
  int reg(const char* name) { return hal::find_controller_register(name)->address; }
  std::uint16_t read_input(const char* name) {
    std::uint16_t v = 0xFFFF;
    EXPECT_EQ(modbus_read_input_registers(ctx, reg(name), 1, &v), 1) << modbus_strerror(errno);
    return v;
  }
  std::uint16_t read_holding(const char* name) {
    std::uint16_t v = 0xFFFF;
    EXPECT_EQ(modbus_read_registers(ctx, reg(name), 1, &v), 1) << modbus_strerror(errno);
    return v;
  }
  // Returns 0 on success or the libmodbus errno (EMBXILADD, EMBXILVAL, ...).
  int write(const char* name, std::uint16_t v) { return modbus_write_register(ctx, reg(name), v) == 1 ? 0 : errno; }
  modbus_t* ctx;
};

}  // namespace

TEST(ModbusServer, ReadsStatusAndWritesTheRecipe) {
  Controller c;
  Client cl(c.server->port());
  ASSERT_TRUE(c.wait_state(State::kIdle));
  EXPECT_EQ(cl.read_input("protocol_version"), hal::kControllerProtocolVersion);
  EXPECT_EQ(cl.read_input("state"), static_cast<int>(State::kIdle));
  EXPECT_EQ(cl.read_input("zone_count"), 4);
  EXPECT_EQ(cl.read_input("zone_1_temperature_c"), 250);  // 25.0 °C
  EXPECT_EQ(cl.write("recipe_sheet_target_c", 1525), 0);
  EXPECT_EQ(cl.read_holding("recipe_sheet_target_c"), 1525);
  EXPECT_NEAR(c.mb.staged_recipe().sheet_target_c, 152.5, 1e-9);
  // Whole blocks in one read each (the table has no holes): the values, then the text.
  const int text = cl.reg("fault_remedy_text");
  std::vector<std::uint16_t> all(hal::controller_table_size(hal::RegisterTable::kInputRegister));
  EXPECT_EQ(modbus_read_input_registers(cl.ctx, 0, text, all.data()), text);
  const int words = static_cast<int>(all.size()) - text;
  EXPECT_EQ(modbus_read_input_registers(cl.ctx, text, words, all.data() + text), words);
  EXPECT_EQ(all[static_cast<std::size_t>(cl.reg("state"))], static_cast<int>(State::kIdle));
}

TEST(ModbusServer, BadRequestsGetExceptionsAndChangeNothing) {
  Controller c;
  Client cl(c.server->port());
  const Recipe before = c.mb.staged_recipe();
  EXPECT_EQ(cl.write("recipe_sheet_target_c", 5000), EMBXILVAL);  // 500 °C: out of the row's range
  EXPECT_EQ(cl.write("recipe_material", 42), EMBXILVAL);
  EXPECT_EQ(cl.write("command", 9), EMBXILVAL);
  EXPECT_EQ(modbus_write_register(cl.ctx, 999, 1), -1);
  EXPECT_EQ(errno, EMBXILADD);
  std::uint16_t v[4];
  EXPECT_EQ(modbus_read_input_registers(cl.ctx, 0, 126, v), -1);  // > 125
  const int ni = hal::controller_table_size(hal::RegisterTable::kInputRegister);
  EXPECT_EQ(modbus_read_input_registers(cl.ctx, ni - 1, 2, v), -1);
  EXPECT_EQ(errno, EMBXILADD);
  std::uint8_t bits[4];
  EXPECT_EQ(modbus_read_bits(cl.ctx, 0, 1, bits), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  EXPECT_EQ(modbus_write_bit(cl.ctx, 0, 1), -1);
  EXPECT_EQ(modbus_mask_write_register(cl.ctx, cl.reg("recipe_soak_s"), 0, 0xFFFF), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  std::uint16_t rw[2] = {1, 1};
  EXPECT_EQ(modbus_write_and_read_registers(cl.ctx, 0, 1, rw, 0, 1, v), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  // FC 16 with one bad value in the middle: none of it is applied.
  const int a = cl.reg("recipe_sheet_target_c");
  std::uint16_t block[3] = {1400, 9999, 10};  // target ok, heat time 999.9 s ok?, timeout 10 s
  block[1] = 65535;                           // heat time 6553.5 s: beyond 3600
  EXPECT_EQ(modbus_write_registers(cl.ctx, a, 3, block), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  // FC 16 onto the command register is refused (commands go through FC 06).
  std::uint16_t cmd[1] = {1};
  EXPECT_EQ(modbus_write_registers(cl.ctx, 0, 1, cmd), -1);
  const Recipe after = c.mb.staged_recipe();
  EXPECT_EQ(after.sheet_target_c, before.sheet_target_c);
  EXPECT_EQ(after.heat_time_s, before.heat_time_s);
  EXPECT_EQ(after.material, before.material);
  EXPECT_EQ(c.state(), State::kIdle);
  EXPECT_GE(c.server->stats().exceptions.load(), 10u);
}

TEST(ModbusServer, StartOnlyFromReadyWithAValidRecipe) {
  Controller c;
  Client cl(c.server->port());
  ASSERT_TRUE(c.wait_state(State::kIdle));
  EXPECT_EQ(cl.write("command", 1), EMBXILVAL);  // Idle: refused
  {
    std::lock_guard lock(c.machine.m);
    c.machine.clamped = true;
  }
  ASSERT_TRUE(c.wait_state(State::kReady));
  EXPECT_EQ(cl.write("recipe_material", 3), 0);            // PETG, cap 160 °C
  EXPECT_EQ(cl.write("recipe_sheet_target_c", 1700), 0);   // 170 °C: each register valid...
  EXPECT_EQ(cl.write("command", 1), EMBXILVAL);            // ...the recipe is not
  EXPECT_EQ(c.state(), State::kReady);
  EXPECT_EQ(cl.write("recipe_sheet_target_c", 1500), 0);
  EXPECT_EQ(cl.write("command", 1), 0);
  ASSERT_TRUE(c.wait_state(State::kHeat));
  EXPECT_EQ(cl.read_input("state"), static_cast<int>(State::kHeat));
  EXPECT_EQ(cl.write("command", 2), 0);  // abort
  ASSERT_TRUE(c.wait_state(State::kAborted));
  EXPECT_EQ(cl.read_input("output_bits") & (1u << hal::kOutContactor), 0u);
}

namespace {
int raw_connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}
}  // namespace

TEST(ModbusServer, HostileClientDoesNotStallOthers) {
  Controller c;
  const int hostile = raw_connect(c.server->port());
  ASSERT_GE(hostile, 0);
  const std::uint8_t partial[] = {0x00, 0x01, 0x00, 0x00, 0x00, 0x06, 0x01, 0x04};  // MBAP + FC, no address
  ASSERT_EQ(::send(hostile, partial, sizeof partial, 0), static_cast<ssize_t>(sizeof partial));
  Client cl(c.server->port());
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 20; ++i) cl.read_input("state");
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(dt, 0.5);  // 20 round trips while the hostile frame is pending
  ::close(hostile);
}

TEST(ModbusServer, RandomMalformedFramesNeverCrashOrChangeOutputs) {
  Controller c;
  ASSERT_TRUE(c.wait_state(State::kIdle));
  const Outputs before = c.mb.latest().out;
  std::mt19937 rng(20261213);
  auto byte = [&] { return static_cast<std::uint8_t>(rng() & 0xFF); };
  const std::uint8_t fcs[] = {1, 2, 3, 4, 5, 6, 7, 8, 11, 12, 15, 16, 17, 20, 21, 22, 23, 24, 43, 0, 0x80, 0xFF};
  int frames = 0;
  for (int conn = 0; conn < 60; ++conn) {
    const int fd = raw_connect(c.server->port());
    ASSERT_GE(fd, 0);
    for (int k = 0; k < 40; ++k) {
      std::vector<std::uint8_t> f;
      const int kind = static_cast<int>(rng() % 4);
      const std::uint8_t fc = kind == 0 ? byte() : fcs[rng() % sizeof fcs];
      std::vector<std::uint8_t> pdu{fc};
      const int n = static_cast<int>(rng() % 12);
      for (int i = 0; i < n; ++i) pdu.push_back(byte());
      if (kind == 1 && fc == 16) {  // a plausible FC 16 with a lying byte count
        pdu = {16, 0, byte(), 0, static_cast<std::uint8_t>(1 + rng() % 4), byte(), byte(), byte()};
      }
      const std::uint16_t len = kind == 2 ? static_cast<std::uint16_t>(rng() % 300) : static_cast<std::uint16_t>(pdu.size() + 1);
      const std::uint16_t proto = kind == 3 ? static_cast<std::uint16_t>(rng() % 3) : 0;
      f = {byte(), byte(), static_cast<std::uint8_t>(proto >> 8), static_cast<std::uint8_t>(proto & 0xFF),
           static_cast<std::uint8_t>(len >> 8), static_cast<std::uint8_t>(len & 0xFF), byte()};
      f.insert(f.end(), pdu.begin(), pdu.end());
      if (rng() % 5 == 0) f.resize(rng() % f.size());  // truncated
      if (::send(fd, f.data(), f.size(), MSG_NOSIGNAL) < 0) break;
      ++frames;
    }
    ::close(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // partial frames time out
  // Still serving, still Idle, outputs as before and never unsafe.
  Client cl(c.server->port());
  EXPECT_EQ(cl.read_input("state"), static_cast<int>(State::kIdle));
  const Outputs after = c.mb.latest().out;
  EXPECT_EQ(after.state, State::kIdle);
  EXPECT_EQ(after.fault_cause, FaultCause::kNone);
  EXPECT_TRUE(outputs_are_safe(after));
  EXPECT_EQ(after.zone_ssr_on, before.zone_ssr_on);
  EXPECT_EQ(after.vent_valve, before.vent_valve);
  EXPECT_EQ(after.heater_contactor, before.heater_contactor);
  {
    std::lock_guard lock(c.machine.m);
    EXPECT_FALSE(c.machine.ever_unsafe);
  }
  EXPECT_GT(frames, 1000);
  // The hostile traffic reached the server and was parsed or rejected (so the checks above
  // are not vacuous). How many of the 60 short-lived connections leave a count depends on
  // timing (a connection closed before its thread reads it counts nothing), so only
  // "some" is asserted here; the outputs and the state above are the point of the test.
  EXPECT_GT(c.server->stats().clients.load(), 1u);
  EXPECT_GT(c.server->stats().requests.load() + c.server->stats().dropped_frames.load(), 0u);
}

TEST(ModbusServer, RandomWellFramedRequestsAreAllAnsweredAndNeverChangeOutputs) {
  Controller c;
  ASSERT_TRUE(c.wait_state(State::kIdle));
  std::mt19937 rng(4711);
  auto byte = [&] { return static_cast<std::uint8_t>(rng() & 0xFF); };
  const int fd = raw_connect(c.server->port());
  ASSERT_GE(fd, 0);
  timeval tv{0, 300000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const std::uint8_t fcs[] = {1, 2, 3, 4, 5, 6, 15, 16, 17, 22, 23, 7, 8, 43, 99};
  int answered = 0, exceptions = 0;
  const int n = 1500;
  for (int k = 0; k < n; ++k) {
    const std::uint8_t fc = fcs[rng() % sizeof fcs];
    std::vector<std::uint8_t> pdu{fc};
    // Sized the way the function code says, so the stream stays framed; contents random.
    auto add = [&](int count) {
      for (int i = 0; i < count; ++i) pdu.push_back(byte());
    };
    if (fc <= 6) {
      add(4);
      if (rng() % 2) pdu[1] = 0;  // often inside the table
    } else if (fc == 15 || fc == 16) {
      add(4);
      const std::uint8_t bytes = static_cast<std::uint8_t>(rng() % 20);
      pdu.push_back(bytes);
      add(bytes);
    } else if (fc == 22) {
      add(6);
    } else if (fc == 23) {
      add(8);
      const std::uint8_t bytes = static_cast<std::uint8_t>(rng() % 10);
      pdu.push_back(bytes);
      add(bytes);
    }
    const auto len = static_cast<std::uint16_t>(pdu.size() + 1);
    std::vector<std::uint8_t> f = {static_cast<std::uint8_t>(k >> 8), static_cast<std::uint8_t>(k & 0xFF), 0, 0,
                                   static_cast<std::uint8_t>(len >> 8), static_cast<std::uint8_t>(len & 0xFF), 1};
    f.insert(f.end(), pdu.begin(), pdu.end());
    ASSERT_EQ(::send(fd, f.data(), f.size(), MSG_NOSIGNAL), static_cast<ssize_t>(f.size())) << "connection dropped at " << k;
    std::uint8_t resp[300];
    const ssize_t got = ::recv(fd, resp, sizeof resp, 0);
    if (got >= 9) {
      ++answered;
      if (resp[7] & 0x80) ++exceptions;
    } else {
      ADD_FAILURE() << "no answer to fc " << int(fc) << " pdu bytes " << pdu.size() << " got " << got;
    }
  }
  ::close(fd);
  EXPECT_EQ(answered, n);  // every request answered, the connection never dropped
  EXPECT_GT(exceptions, n / 2);
  const Outputs after = c.mb.latest().out;
  EXPECT_EQ(after.state, State::kIdle);
  EXPECT_TRUE(outputs_are_safe(after));
  std::lock_guard lock(c.machine.m);
  EXPECT_FALSE(c.machine.ever_unsafe);
}

// Two clients writing different recipe fields at once: each sees its own write land every
// time (a copy-edit-store per write lost the other client's concurrent update).
TEST(ModbusServer, ConcurrentRecipeWritesAreNeverLost) {
  Controller c;
  std::atomic<int> lost{0};
  auto writer = [&](const char* name, std::uint16_t base) {
    Client cl(c.server->port());
    for (std::uint16_t i = 0; i < 600; ++i) {
      const auto v = static_cast<std::uint16_t>(base + (i % 200));
      if (cl.write(name, v) != 0) ++lost;
      if (cl.read_holding(name) != v) ++lost;
    }
  };
  std::thread a(writer, "recipe_sheet_target_c", 1000);  // 100.0 .. 119.9 °C
  std::thread b(writer, "recipe_soak_s", 100);           // 10.0 .. 29.9 s
  a.join();
  b.join();
  EXPECT_EQ(lost.load(), 0);
  EXPECT_NEAR(c.mb.staged_recipe().sheet_target_c, 119.9, 1e-9);
  EXPECT_NEAR(c.mb.staged_recipe().soak_s, 29.9, 1e-9);
}

TEST(ModbusServer, ARefusedStartLeavesItsReasonForTheHost) {
  Controller c;
  Client cl(c.server->port());
  ASSERT_TRUE(c.wait_state(State::kIdle));
  const std::uint16_t before = cl.read_input("start_request_count");
  EXPECT_EQ(cl.write("command", 1), EMBXILVAL);  // Idle: no sheet
  std::uint16_t after = before;
  for (int i = 0; i < 100 && after == before; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    after = cl.read_input("start_request_count");
  }
  EXPECT_EQ(after, before + 1);
  EXPECT_EQ(cl.read_input("last_recipe_check"), static_cast<int>(RecipeCheck::kNotReady));
  {
    std::lock_guard lock(c.machine.m);
    c.machine.clamped = true;
  }
  ASSERT_TRUE(c.wait_state(State::kReady));
  EXPECT_EQ(cl.write("recipe_material", 3), 0);           // PETG, cap 160 °C
  EXPECT_EQ(cl.write("recipe_sheet_target_c", 1700), 0);  // 170 °C
  EXPECT_EQ(cl.write("command", 1), EMBXILVAL);
  for (int i = 0; i < 100 && cl.read_input("start_request_count") != before + 2; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(cl.read_input("last_recipe_check"), static_cast<int>(RecipeCheck::kAboveMaterialLimit));
  EXPECT_EQ(c.state(), State::kReady);
}

// When every slot is taken, a new connection closes the least recently active one: idle
// leaked sockets go, a client that keeps talking stays.
TEST(ModbusServer, WhenFullTheLeastRecentlyActiveConnectionIsClosed) {
  Controller c;
  Client host(c.server->port());
  std::vector<int> leaked;
  for (int i = 0; i < 20; ++i) {
    leaked.push_back(raw_connect(c.server->port()));
    ASSERT_GE(leaked.back(), 0);
    EXPECT_EQ(host.read_input("protocol_version"), hal::kControllerProtocolVersion) << "after leak " << i;
  }
  Client late(c.server->port());  // a host that connects after the leak still gets in
  EXPECT_EQ(late.read_input("protocol_version"), hal::kControllerProtocolVersion);
  EXPECT_EQ(host.read_input("protocol_version"), hal::kControllerProtocolVersion);
  EXPECT_GE(c.server->stats().evicted.load(), 20u - 8u + 1u);
  for (int fd : leaked) ::close(fd);
}
