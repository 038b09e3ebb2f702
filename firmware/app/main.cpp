// thermoform-fw: the thermoformer controller. Its issue has not landed yet: it answers --help
// and --version and refuses to run rather than pretend to control a machine.
#include <iostream>

#include <CLI/CLI.hpp>

#include "tf/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"thermoform-fw: controller firmware for a retrofitted vacuum former. Not implemented in this version."};
  app.set_version_flag("--version", std::string("thermoform-fw ") + tf::kVersion);
  CLI11_PARSE(app, argc, argv);
  std::cerr << "thermoform-fw: the controller is not part of this version yet\n";
  return 2;
}
