#pragma once
// Serial port discovery with libserialport, so a config can name an RS-485 adapter by its
// USB identity instead of a /dev/ttyUSBn number that changes between boots.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "tf/hal/result.hpp"

namespace tf::hal {

struct SerialPortInfo {
  std::string name;         // "/dev/ttyUSB0"
  std::string description;  // libserialport's description
  std::string transport;    // "native", "usb", "bluetooth"
  std::optional<int> usb_vid;  // present for USB ports
  std::optional<int> usb_pid;
  std::string usb_serial;
  std::string usb_manufacturer;
  std::string usb_product;
};

// What the config names: any field left empty matches every port.
struct UsbSerialIdentity {
  std::optional<int> usb_vid;
  std::optional<int> usb_pid;
  std::string usb_serial;
};

// All serial ports the system has (may be empty; kIo when libserialport fails).
Result<std::vector<SerialPortInfo>> list_serial_ports();

// The one port matching the identity among `ports`: kNotFound when none matches (listing the
// USB ports there are), kInvalidConfig when several match (listing them: add usb_serial).
Result<std::string> resolve_serial_port(const UsbSerialIdentity& identity, const std::vector<SerialPortInfo>& ports);
// Same, on the system's ports.
Result<std::string> resolve_serial_port(const UsbSerialIdentity& identity);

// "vid 0403 pid 6001 serial A10K3XYZ" (hex, 4 digits).
std::string describe(const UsbSerialIdentity& identity);
// JSON for --list-serial-ports: [{"name":..,"description":..,"transport":..,"usb_vid":"0403",...}]
nlohmann::json serial_ports_to_json(const std::vector<SerialPortInfo>& ports);

}  // namespace tf::hal
