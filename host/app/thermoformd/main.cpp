// thermoformd: the host daemon (host/src/daemon/, docs/api.md, docs/console.md).
#include "tf/host/daemon.hpp"

int main(int argc, char** argv) { return tf::host::run_thermoformd(argc, argv); }
