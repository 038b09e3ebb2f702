#include "tf/host/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdlib>
#include <stdexcept>

namespace tf::host {

void setup_logging(const std::string& level) {
  std::string name = level;
  if (name.empty()) {
    const char* env = std::getenv("TF_LOG_LEVEL");
    name = env ? env : "info";
  }
  const auto lvl = spdlog::level::from_str(name);
  // from_str maps unknown names to "off"; only "off" itself may mean off.
  if (lvl == spdlog::level::off && name != "off")
    throw std::invalid_argument("unknown log level '" + name +
                                "'; use trace, debug, info, warn, error or off");
  auto logger = spdlog::stderr_color_mt("tf");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^[%l]%$ %v");
  spdlog::set_level(lvl);
}

}  // namespace tf::host
