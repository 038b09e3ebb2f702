#pragma once
// The controller's view of the machine: fill the core's Inputs, apply its Outputs.
// Implementations: HalMachineIo (field devices and lines through tf::hal, machine_io_hal.hpp).
#include "tf/fw/control_core.hpp"

namespace tf::fw {

class MachineIo {
 public:
  virtual ~MachineIo() = default;
  // Fills the switch and field-device fields of `in` (not the host fields). Must not wait on
  // a field bus: values polled elsewhere are copied with their timestamps.
  virtual void read_inputs(Inputs& in, double now_s) = 0;
  // Applies the outputs. Returns false if some output could not be written (the next
  // read_inputs reports output_write_ok = false and the core faults).
  virtual bool write_outputs(const Outputs& out) = 0;
};

}  // namespace tf::fw
