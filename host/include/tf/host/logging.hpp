#pragma once
// Logging setup shared by thermoform and thermoformd: spdlog to stderr, level from
// --log-level or TF_LOG_LEVEL (trace, debug, info, warn, error, off).
#include <string>

namespace tf::host {

// Throws std::invalid_argument naming the level when it is not one of the above.
void setup_logging(const std::string& level = "");

}  // namespace tf::host
