#pragma once
// Digital lines of the simulated machine for a controller in the same process (config lines
// of type "simulated"): hal::DigitalInput / DigitalOutput bound to the plant's switches and
// actuators through SimulatedMachine (thread-safe; they never fail unless the machine is gone).
#include <memory>

#include "tf/hal/digital_line.hpp"
#include "tf/hal/machine_config.hpp"

namespace tf::hil {

class SimulatedMachine;

class SimulatedInput final : public hal::DigitalInput {
 public:
  SimulatedInput(SimulatedMachine& machine, hal::InputSignal signal) : machine_(&machine), signal_(signal) {}
  hal::Result<bool> read() override;

 private:
  SimulatedMachine* machine_;
  hal::InputSignal signal_;
};

// An actuator line: one of hal::OutputSignal, or a heater zone's SSR (zone >= 0).
class SimulatedOutput final : public hal::DigitalOutput {
 public:
  SimulatedOutput(SimulatedMachine& machine, hal::OutputSignal signal) : machine_(&machine), signal_(signal) {}
  SimulatedOutput(SimulatedMachine& machine, int zone) : machine_(&machine), zone_(zone) {}
  hal::Result<void> write(bool on) override;

 private:
  SimulatedMachine* machine_;
  hal::OutputSignal signal_ = hal::OutputSignal::kHeaterContactor;
  int zone_ = -1;
};

}  // namespace tf::hil
