#pragma once
// `thermoform` subcommands register themselves: each lives in one file
// host/app/thermoform/cmd_NAME.cpp with
//   static tf::host::CommandRegistrar reg{"NAME", "one-line help", [](CLI::App& cmd) {
//     ... add options ...; return [=]() -> int { ... run ...; return 0; }; }};
// so adding a command never touches main.cpp.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace tf::host {

using CommandRun = std::function<int()>;
using CommandSetup = std::function<CommandRun(CLI::App&)>;

struct CommandSpec {
  std::string name;
  std::string help;
  CommandSetup setup;
};

std::vector<CommandSpec>& command_registry();

struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string help, CommandSetup setup) {
    command_registry().push_back({std::move(name), std::move(help), std::move(setup)});
  }
};

}  // namespace tf::host
