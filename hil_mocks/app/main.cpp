// thermoform-hil: the simulated machine's field devices. Its issue has not landed yet.
#include <iostream>

#include <CLI/CLI.hpp>

#include "tf/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"thermoform-hil: simulated vacuum former (mock field devices over Modbus). Not implemented in this version."};
  app.set_version_flag("--version", std::string("thermoform-hil ") + tf::kVersion);
  CLI11_PARSE(app, argc, argv);
  std::cerr << "thermoform-hil: the simulated machine is not part of this version yet\n";
  return 2;
}
