// An outside Modbus client (mbpoll, Debian's package) drives a running
// `thermoform-sim --modbus-tcp 127.0.0.1:PORT` through the documented registers: it
// reads the state, stages a recipe, is refused an out-of-range write, starts a cycle, keeps
// the heartbeat and sees the cycle complete. Addresses come from --print-register-map.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "tf/hal/controller_register_map.hpp"
#include "process_rig.hpp"

using process_rig::free_port;

namespace {

const std::string kFw = std::string(TF_BINARY_DIR) + "/bin/thermoform-fw";
const std::string kSim = std::string(TF_BINARY_DIR) + "/bin/thermoform-sim";

std::string run(const std::string& cmd, int* rc = nullptr) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int st = ::pclose(p);
  if (rc) *rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

struct Mbpoll {
  int port;
  std::map<std::string, int> addr;
  // Reads one register (input: -t 3, holding: -t 4); -1 on failure.
  int read(const std::string& name, bool input = true) {
    int rc = 0;
    const std::string out = run("mbpoll -1 -0 -o 1 -t " + std::string(input ? "3" : "4") + " -r " +
                                    std::to_string(addr.at(name)) + " -p " + std::to_string(port) + " 127.0.0.1",
                                &rc);
    const auto pos = out.rfind("]:");
    if (rc != 0 || pos == std::string::npos) return -1;
    return std::stoi(out.substr(pos + 2));
  }
  int write(const std::string& name, int value) {
    int rc = 0;
    run("mbpoll -1 -0 -o 1 -t 4 -r " + std::to_string(addr.at(name)) + " -p " + std::to_string(port) + " 127.0.0.1 " +
            std::to_string(value),
        &rc);
    return rc;
  }
};

}  // namespace

// The board's program carries no simulated machine: no tf::hil symbol is linked in.
TEST(ExternalClient, ThermoformFwLinksNoSimulatedMachine) {
  ASSERT_TRUE(std::filesystem::exists(kFw)) << kFw;
  int rc = -1;
  const std::string syms = run("nm -C " + kFw, &rc);
  ASSERT_EQ(rc, 0) << syms.substr(0, 400);
  EXPECT_NE(syms.find("tf::fw::ControlCore::tick"), std::string::npos);  // the check can see symbols
  EXPECT_EQ(syms.find("tf::hil::"), std::string::npos);
  EXPECT_NE(run(kFw + " --help").find("--config"), std::string::npos);
  EXPECT_EQ(run(kFw + " --help").find("--hil"), std::string::npos);
}

TEST(ExternalClient, MbpollReadsStateAndRunsACycle) {
  ASSERT_TRUE(std::filesystem::exists(kSim)) << kSim;
  ASSERT_EQ(::system("command -v mbpoll >/dev/null"), 0) << "mbpoll (Debian package mbpoll) is not installed";
  Mbpoll mb{free_port(), {}};
  for (const auto& r : nlohmann::json::parse(run(kFw + " --print-register-map")))
    mb.addr[r["name"].get<std::string>()] = r["address"].get<int>();
  const std::string log = (std::filesystem::temp_directory_path() / ("tf_fw_ext_" + std::to_string(::getpid()) + ".log")).string();
  // The heartbeat window is in simulated seconds: the default 5 s is 1 s of wall time at 5x,
  // and each beat here is a new mbpoll process (fork, exec, connect), two per loop. On a
  // loaded machine that missed the window and the controller, rightly, latched
  // heartbeat_lost mid-cycle. 30 simulated seconds is 6 s of wall time per beat.
  const std::string cfg = (std::filesystem::temp_directory_path() / ("tf_fw_ext_" + std::to_string(::getpid()) + ".json")).string();
  {
    std::ofstream(cfg) << R"({"firmware": {"host_heartbeat_timeout_s": 30}})";
  }
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stderr);
    const std::string where = "127.0.0.1:" + std::to_string(mb.port);
    ::execl(kSim.c_str(), kSim.c_str(), "--speed", "5", "--config", cfg.c_str(), "--modbus-tcp", where.c_str(),
            "--duration-s", "90", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  // Ready (the simulated sheet is clamped at start).
  int state = -1;
  for (int i = 0; i < 100 && state != 1; ++i) {
    state = mb.read("state");
    if (state != 1) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(state, 1) << run("cat " + log);
  EXPECT_EQ(mb.read("protocol_version"), tf::hal::kControllerProtocolVersion);
  EXPECT_EQ(mb.read("zone_count"), 4);
  EXPECT_EQ(mb.read("sheet_temperature_c"), 250);  // 25.0 °C, 0.1 °C counts
  // Recipe through the holding registers: end the heat on time (3.0 s), target 140.0 °C,
  // pump only.
  EXPECT_EQ(mb.write("recipe_heat_end", 2), 0);
  EXPECT_EQ(mb.write("recipe_heat_time_s", 30), 0);
  EXPECT_EQ(mb.write("recipe_sheet_target_c", 1400), 0);
  EXPECT_EQ(mb.write("recipe_use_tank", 0), 0);  // 3 s of heat does not charge the reservoir
  EXPECT_EQ(mb.read("recipe_sheet_target_c", false), 1400);
  EXPECT_NE(mb.write("recipe_sheet_target_c", 4500), 0);  // 450 °C: refused by the server
  EXPECT_EQ(mb.read("recipe_sheet_target_c", false), 1400);
  EXPECT_EQ(mb.write("command", 1), 0);  // start
  // Keep the heartbeat while watching the phases go by until Done.
  std::vector<int> seen;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  int beat = 0;
  while (std::chrono::steady_clock::now() < end) {
    mb.write("heartbeat", ++beat);
    const int s = mb.read("state");
    if (s >= 0 && (seen.empty() || seen.back() != s)) seen.push_back(s);
    if (s == 9 || s == 11) break;
  }
  const std::vector<int> expected = {2, 3, 4, 5, 6, 7, 8, 9};  // heat .. done
  // mbpoll polls a few times a second: a short phase may fall between two reads, but
  // what it saw is in order and ends in Done.
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), 9) << "fault " << mb.read("fault_cause") << "\n" << run("cat " + log);
  std::size_t j = 0;
  for (int s : seen) {
    while (j < expected.size() && expected[j] != s) ++j;
    EXPECT_LT(j, expected.size()) << "state " << s << " out of order";
  }
  EXPECT_EQ(mb.read("cycle_count_low"), 1);
  EXPECT_EQ(mb.read("fault_cause"), 0);
  ::kill(pid, SIGTERM);
  int st = 0;
  ::waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << run("cat " + log);
  std::filesystem::remove(log);
  std::filesystem::remove(cfg);
}

// The normal config path across processes: thermoform-hil serves the simulated machine's
// field devices and I/O module (lines over Modbus too), thermoform-fw --config drives it;
// mbpoll sees Ready, then the e-stop pressed on the simulated machine latches fault 1.
TEST(ExternalClient, ControllerWithAConfigFileAgainstThermoformHil) {
  const std::string hil_bin = std::string(TF_BINARY_DIR) + "/bin/thermoform-hil";
  ASSERT_TRUE(std::filesystem::exists(hil_bin)) << hil_bin;
  const std::string cfg = (std::filesystem::temp_directory_path() / ("tf_fw_cfg_" + std::to_string(::getpid()) + ".json")).string();
  std::filesystem::remove(cfg);
  FILE* hil = ::popen((hil_bin + " --modbus-tcp 127.0.0.1:0 --write-config " + cfg + " >/dev/null 2>&1").c_str(), "w");
  ASSERT_NE(hil, nullptr);
  for (int i = 0; i < 100 && !std::filesystem::exists(cfg); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the file is complete once written
  ASSERT_TRUE(std::filesystem::exists(cfg));
  Mbpoll mb{free_port(), {}};
  for (const auto& r : nlohmann::json::parse(run(kFw + " --print-register-map")))
    mb.addr[r["name"].get<std::string>()] = r["address"].get<int>();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string where = "127.0.0.1:" + std::to_string(mb.port);
    ::execl(kFw.c_str(), kFw.c_str(), "--config", cfg.c_str(), "--modbus-tcp", where.c_str(), "--duration-s", "60",
            static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int state = -1;
  for (int i = 0; i < 100 && state != 1; ++i) {
    state = mb.read("state");
    if (state != 1) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(state, 1);  // thermoform-hil starts with a sheet clamped
  std::fputs("estop on\n", hil);
  std::fflush(hil);
  int cause = -1;
  for (int i = 0; i < 50 && cause != 1; ++i) {
    cause = mb.read("fault_cause");
    if (cause != 1) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(cause, 1);
  EXPECT_EQ(mb.read("state"), 11);
  EXPECT_EQ(mb.write("command", 3), 0);  // reset while pressed: accepted as a command, refused by the core
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(mb.read("state"), 11);
  std::fputs("estop off\n", hil);
  std::fflush(hil);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(mb.read("state"), 11);  // released: still latched, no restart
  EXPECT_EQ(mb.write("command", 3), 0);
  int after = -1;
  for (int i = 0; i < 30 && after != 1; ++i) {
    after = mb.read("state");
    if (after != 1) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(after, 1);  // reset: Idle, and on to Ready (sheet still clamped), not a cycle
  ::kill(pid, SIGTERM);
  int st = 0;
  ::waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  std::fputs("quit\n", hil);
  ::pclose(hil);
  std::filesystem::remove(cfg);
}
