// thermoformd: the host daemon (jobs, recipes, cycles in SQLite, HTTP/JSON API, operator
// console, controller link, camera registration). Its issue has not landed yet: it answers
// --help and --version and refuses to start rather than pretend to serve.
#include <iostream>

#include <CLI/CLI.hpp>

#include "tf/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"thermoformd: host daemon for the thermoforming toolchain (HTTP/JSON API, operator\n"
               "console, job and cycle database, controller link). Not implemented in this version."};
  app.set_version_flag("--version", std::string("thermoformd ") + tf::kVersion);
  CLI11_PARSE(app, argc, argv);
  std::cerr << "thermoformd: the daemon is not part of this version yet; use `thermoform` for the "
               "digital pipeline and `thermoform-fw --hil` for the simulated machine\n";
  return 2;
}
