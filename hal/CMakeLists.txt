# tf::hal: hardware interfaces (digital lines, Modbus, serial ports, clock) and Linux backends.
tf_library(tf_hal
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MODBUS PkgConfig::GPIOD PkgConfig::SERIALPORT spdlog::spdlog)
# thermoform-hal: serial-port listing, profile tables, config check and I/O probe.
tf_executable(thermoform-hal SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/app/thermoform_hal.cpp
  LIBS tf_hal CLI11::CLI11 nlohmann_json::nlohmann_json)
