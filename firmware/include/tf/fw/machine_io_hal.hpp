#pragma once
// MachineIo through tf::hal: the lines and field devices of the machine config's "io"
// section. GPIO and in-process ("simulated") lines are read and written in the tick; every
// Modbus item (temperature controllers, drive, sensors, Modbus I/O points) is polled by
// poll() — from its own thread in real time, or called by a test between ticks — into a
// timestamped image the tick copies without waiting (try_lock). A failed write drives every
// output it can reach to the safe state and is reported to the core (output_write_ok).
#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tf/fw/machine_io.hpp"
#include "tf/hal/clock.hpp"
#include "tf/hal/machine_config.hpp"

namespace tf::fw {

// Where lines of type "simulated" come from (thermoform-fw --hil: the simulated machine in
// the same process). Without it such a config is refused.
struct SimulatedLineProvider {
  std::function<std::unique_ptr<hal::DigitalInput>(hal::InputSignal)> input;
  std::function<std::unique_ptr<hal::DigitalOutput>(hal::OutputSignal)> output;
  std::function<std::unique_ptr<hal::DigitalOutput>(int zone)> zone_ssr;
};

// Sets the equipment flags and the zones of `cfg` from the io section (what the machine has).
void apply_io_equipment(FirmwareConfig& cfg, const hal::IoConfig& io, const std::string& where);

class HalMachineIo final : public MachineIo {
 public:
  // Opens the buses and lines. Throws FwError naming the item.
  HalMachineIo(const hal::IoConfig& io, const FirmwareConfig& cfg, const hal::Clock& clock,
               const SimulatedLineProvider* simulated = nullptr);
  ~HalMachineIo() override;
  void read_inputs(Inputs& in, double now_s) override;
  bool write_outputs(const Outputs& out) override;
  // One pass over every Modbus item (reads, then the latest outputs). Blocks on the buses.
  void poll();
  void start_polling(double min_period_s = 0.01);
  void stop_polling();
  std::uint64_t polls() const { return polls_.load(); }
  // Drives every output to its safe value (used at start-up, on failure and at exit).
  void write_safe_outputs();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> polls_{0};
  std::thread poller_;
};

}  // namespace tf::fw
