# tf::fw: the controller. The control core is pure logic; I/O only through tf::hal interfaces.
tf_library(tf_fw
  PUBLIC tf_hal
  PRIVATE PkgConfig::MODBUS nlohmann_json::nlohmann_json spdlog::spdlog)
# thermoform-fw links tf_hil only for its --hil mode (the simulated machine in-process);
# the control core library tf_fw never does.
file(GLOB fw_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
tf_executable(thermoform-fw SOURCES ${fw_app_sources}
  LIBS tf_fw tf_hil CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::MODBUS)
