// libgpiod backend error paths (no GPIO chips exist here) and serial-port discovery.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tf/hal/digital_line.hpp"
#include "tf/hal/serial_ports.hpp"

using namespace tf::hal;

TEST(GpiodLines, MissingChipIsNotFoundNamingTheChip) {
  GpioLineSpec spec{"gpiochip-thermoform-absent", 17, true, "test"};
  auto in = GpiodInput::open(spec);
  ASSERT_FALSE(in);
  EXPECT_EQ(in.error().code, HalError::Code::kNotFound);
  EXPECT_NE(in.error().message.find("gpiochip-thermoform-absent"), std::string::npos) << in.error().message;
  auto out = GpiodOutput::open(spec);
  ASSERT_FALSE(out);
  EXPECT_EQ(out.error().code, HalError::Code::kNotFound);
  EXPECT_NE(out.error().message.find("gpiochip-thermoform-absent"), std::string::npos) << out.error().message;
  // A path that is not there either.
  auto by_path = GpiodInput::open({"/dev/gpiochip-thermoform-absent", 0, false, "test"});
  ASSERT_FALSE(by_path);
  EXPECT_EQ(by_path.error().code, HalError::Code::kNotFound) << by_path.error().message;
}

TEST(GpiodLines, EmptyChipNameIsAConfigError) {
  auto in = GpiodInput::open({"", 0, false, "test"});
  ASSERT_FALSE(in);
  EXPECT_EQ(in.error().code, HalError::Code::kInvalidConfig);
}

namespace {
std::vector<SerialPortInfo> sample_ports() {
  SerialPortInfo native{"/dev/ttyS0", "Serial port", "native", std::nullopt, std::nullopt, "", "", ""};
  SerialPortInfo ftdi1{"/dev/ttyUSB0", "FT232R USB UART", "usb", 0x0403, 0x6001, "A10K3XYZ", "FTDI", "FT232R USB UART"};
  SerialPortInfo ftdi2{"/dev/ttyUSB1", "FT232R USB UART", "usb", 0x0403, 0x6001, "B20Q9ABC", "FTDI", "FT232R USB UART"};
  SerialPortInfo ch340{"/dev/ttyUSB2", "USB Serial", "usb", 0x1a86, 0x7523, "", "QinHeng", "USB Serial"};
  return {native, ftdi1, ftdi2, ch340};
}
}  // namespace

TEST(SerialPorts, EnumerationRuns) {
  auto ports = list_serial_ports();
  ASSERT_TRUE(ports) << ports.error().message;
  for (const auto& p : *ports) {
    EXPECT_FALSE(p.name.empty());
    EXPECT_TRUE(p.transport == "native" || p.transport == "usb" || p.transport == "bluetooth");
  }
  const auto j = serial_ports_to_json(*ports);
  EXPECT_TRUE(j.is_array());
  EXPECT_EQ(j.size(), ports->size());
}

TEST(SerialPorts, ResolveByUsbIdentity) {
  const auto ports = sample_ports();
  auto one = resolve_serial_port({0x1a86, 0x7523, ""}, ports);
  ASSERT_TRUE(one) << one.error().message;
  EXPECT_EQ(*one, "/dev/ttyUSB2");
  auto by_serial = resolve_serial_port({0x0403, 0x6001, "B20Q9ABC"}, ports);
  ASSERT_TRUE(by_serial);
  EXPECT_EQ(*by_serial, "/dev/ttyUSB1");
  auto serial_only = resolve_serial_port({std::nullopt, std::nullopt, "A10K3XYZ"}, ports);
  ASSERT_TRUE(serial_only);
  EXPECT_EQ(*serial_only, "/dev/ttyUSB0");
}

TEST(SerialPorts, SeveralMatchesListThemAndAskForTheSerial) {
  auto r = resolve_serial_port({0x0403, 0x6001, ""}, sample_ports());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kInvalidConfig);
  const auto& m = r.error().message;
  EXPECT_NE(m.find("2 serial ports match"), std::string::npos) << m;
  EXPECT_NE(m.find("/dev/ttyUSB0"), std::string::npos) << m;
  EXPECT_NE(m.find("/dev/ttyUSB1"), std::string::npos) << m;
  EXPECT_NE(m.find("usb_serial"), std::string::npos) << m;
}

TEST(SerialPorts, NoMatchListsTheUsbPortsPresent) {
  auto r = resolve_serial_port({0x067b, 0x2303, ""}, sample_ports());
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, HalError::Code::kNotFound);
  const auto& m = r.error().message;
  EXPECT_NE(m.find("vid 067b pid 2303"), std::string::npos) << m;
  EXPECT_NE(m.find("/dev/ttyUSB2"), std::string::npos) << m;
  EXPECT_EQ(m.find("/dev/ttyS0"), std::string::npos) << m;  // native ports have no USB identity
  auto none = resolve_serial_port({0x067b, 0x2303, ""}, {});
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("none"), std::string::npos) << none.error().message;
}

TEST(SerialPorts, JsonRenderingCarriesTheUsbIdentityInHex) {
  const auto j = serial_ports_to_json(sample_ports());
  ASSERT_EQ(j.size(), 4u);
  EXPECT_EQ(j[0]["name"], "/dev/ttyS0");
  EXPECT_FALSE(j[0].contains("usb_vid"));
  EXPECT_EQ(j[1]["usb_vid"], "0403");
  EXPECT_EQ(j[1]["usb_pid"], "6001");
  EXPECT_EQ(j[1]["usb_serial"], "A10K3XYZ");
  EXPECT_EQ(j[3]["usb_vid"], "1a86");
  EXPECT_EQ(j[3]["transport"], "usb");
}
