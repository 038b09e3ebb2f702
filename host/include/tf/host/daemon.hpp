#pragma once
// thermoformd, the host daemon: jobs, recipes, cycles and telemetry in SQLite, the HTTP/JSON
// API and the operator console, the controller link (docs/api.md, docs/console.md). The code
// lives in host/src/daemon/; this is the one entry point its program calls.
namespace tf::host {

// Parses thermoformd's command line and runs until SIGINT/SIGTERM; returns the exit code.
int run_thermoformd(int argc, char** argv);

}  // namespace tf::host
