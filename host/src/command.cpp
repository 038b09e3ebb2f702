#include "tf/host/command.hpp"

namespace tf::host {

std::vector<CommandSpec>& command_registry() {
  static std::vector<CommandSpec> registry;
  return registry;
}

}  // namespace tf::host
