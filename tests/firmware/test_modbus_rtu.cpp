// The controller's Modbus RTU server over a socat pty pair with a libmodbus RTU client:
// reads, a validated write, an exception, requests for another unit ignored.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <thread>

#include <modbus/modbus.h>

#include "tf/fw/modbus_server.hpp"
#include "tf/hal/controller_register_map.hpp"

using namespace tf::fw;
namespace fs = std::filesystem;

namespace {

struct PtyPair {
  PtyPair() {
    dir = fs::temp_directory_path() / ("tf_fw_rtu_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    a = (dir / "a").string();
    b = (dir / "b").string();
    pid = ::fork();
    if (pid == 0) {
      const std::string x = "pty,raw,echo=0,link=" + a, y = "pty,raw,echo=0,link=" + b;
      ::execlp("socat", "socat", x.c_str(), y.c_str(), static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    for (int i = 0; i < 200 && !(fs::exists(a) && fs::exists(b)); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ~PtyPair() {
    ::kill(pid, SIGTERM);
    ::waitpid(pid, nullptr, 0);
    fs::remove_all(dir);
  }
  fs::path dir;
  std::string a, b;
  pid_t pid = -1;
};

}  // namespace

TEST(ModbusRtu, ServesTheRegisterTableOverASerialLine) {
  PtyPair pty;
  ASSERT_TRUE(fs::exists(pty.a) && fs::exists(pty.b)) << "socat did not create the pty pair";
  HostMailbox mb;
  FirmwareConfig cfg;
  ModbusServerOptions opt;
  opt.unit_id = 7;
  auto server = ControllerModbusServer::start_rtu(mb, cfg, pty.a, opt);
  modbus_t* ctx = modbus_new_rtu(pty.b.c_str(), opt.rtu_baud, opt.rtu_parity, 8, opt.rtu_stop_bits);
  ASSERT_NE(ctx, nullptr);
  ASSERT_EQ(modbus_connect(ctx), 0) << modbus_strerror(errno);
  modbus_set_response_timeout(ctx, 0, 300000);
  modbus_set_slave(ctx, 7);
  const int proto = tf::hal::find_controller_register("protocol_version")->address;
  const int target = tf::hal::find_controller_register("recipe_sheet_target_c")->address;
  std::uint16_t v = 0;
  ASSERT_EQ(modbus_read_input_registers(ctx, proto, 1, &v), 1) << modbus_strerror(errno);
  EXPECT_EQ(v, tf::hal::kControllerProtocolVersion);
  EXPECT_EQ(modbus_write_register(ctx, target, 1455), 1) << modbus_strerror(errno);
  EXPECT_NEAR(mb.staged_recipe().sheet_target_c, 145.5, 1e-9);
  EXPECT_EQ(modbus_write_register(ctx, target, 9000), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  // Another unit's request is not answered; a broadcast write is not acted on.
  modbus_set_slave(ctx, 8);
  EXPECT_EQ(modbus_read_input_registers(ctx, proto, 1, &v), -1);
  modbus_set_slave(ctx, 0);
  modbus_write_register(ctx, target, 1200);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_NEAR(mb.staged_recipe().sheet_target_c, 145.5, 1e-9);
  modbus_set_slave(ctx, 7);
  modbus_flush(ctx);
  EXPECT_EQ(modbus_read_registers(ctx, target, 1, &v), 1) << modbus_strerror(errno);
  EXPECT_EQ(v, 1455);
  modbus_close(ctx);
  modbus_free(ctx);
  server->stop();
}
