// thermoform: the user CLI of the digital pipeline. Subcommands live in cmd_*.cpp beside
// this file and register themselves (tf/host/command.hpp).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <exception>
#include <iostream>

#include "tf/host/command.hpp"
#include "tf/host/logging.hpp"
#include "tf/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"thermoform: from a textured 3D model to the print image, the mold and the formed-sheet\n"
               "simulation for a vacuum former (Computational Thermoforming, SIGGRAPH 2016)."};
  app.set_version_flag("--version", std::string("thermoform ") + tf::kVersion);
  std::string log_level;
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off (default: info)");
  app.require_subcommand(1);

  auto& registry = tf::host::command_registry();
  std::sort(registry.begin(), registry.end(), [](auto& a, auto& b) { return a.name < b.name; });
  tf::host::CommandRun run;
  for (auto& spec : registry) {
    CLI::App* sub = app.add_subcommand(spec.name, spec.help);
    auto body = spec.setup(*sub);
    sub->callback([&run, body]() { run = body; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    tf::host::setup_logging(log_level);
    return run ? run() : 2;
  } catch (const std::exception& e) {
    std::cerr << "thermoform: error: " << e.what() << "\n";
    return 1;
  }
}
