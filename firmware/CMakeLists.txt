# tf::fw: the controller. The control core is pure logic; I/O only through tf::hal interfaces.
tf_library(tf_fw
  PUBLIC tf_hal
  PRIVATE PkgConfig::MODBUS nlohmann_json::nlohmann_json spdlog::spdlog)
# thermoform-fw is the program for the machine's board: it links no simulated machine
# (thermoform-sim in hil_mocks/sim_app runs the controller against one).
file(GLOB fw_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
tf_executable(thermoform-fw SOURCES ${fw_app_sources}
  LIBS tf_fw CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PkgConfig::MODBUS)
