# tf::hal: hardware interfaces (digital lines, Modbus, serial ports, clock) and Linux backends.
tf_library(tf_hal
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MODBUS PkgConfig::GPIOD PkgConfig::SERIALPORT spdlog::spdlog)
