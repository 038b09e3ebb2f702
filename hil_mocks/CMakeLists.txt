# tf::hil: the simulated machine (plant physics, mock field devices over real Modbus, faults).
tf_library(tf_hil
  PUBLIC tf_hal
  PRIVATE PkgConfig::MODBUS nlohmann_json::nlohmann_json spdlog::spdlog)
file(GLOB hil_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
tf_executable(thermoform-hil SOURCES ${hil_app_sources}
  LIBS tf_hil CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::MODBUS)
# thermoform-sim: the controller (tf_fw) against the simulated machine in one process, the
# one-command simulated machine (thermoform-fw, the board's program, links no tf_hil).
file(GLOB sim_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim_app/*.cpp)
tf_executable(thermoform-sim SOURCES ${sim_app_sources}
  LIBS tf_fw tf_hil CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::MODBUS)
