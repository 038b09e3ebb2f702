// Serial port enumeration and lookup by USB identity (libserialport).
#include "tf/hal/serial_ports.hpp"

#include <libserialport.h>

#include <cstdio>
#include <nlohmann/json.hpp>

namespace tf::hal {
namespace {

std::string str_or_empty(const char* s) { return s ? std::string(s) : std::string(); }

std::string hex4(int v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04x", v & 0xFFFF);
  return b;
}

bool matches(const UsbSerialIdentity& id, const SerialPortInfo& p) {
  if (!p.usb_vid) return false;  // only USB ports have an identity
  if (id.usb_vid && *id.usb_vid != *p.usb_vid) return false;
  if (id.usb_pid && (!p.usb_pid || *id.usb_pid != *p.usb_pid)) return false;
  if (!id.usb_serial.empty() && id.usb_serial != p.usb_serial) return false;
  return true;
}

std::string port_line(const SerialPortInfo& p) {
  std::string s = p.name;
  if (p.usb_vid) s += " (vid " + hex4(*p.usb_vid) + " pid " + hex4(p.usb_pid.value_or(0)) +
                      (p.usb_serial.empty() ? "" : " serial " + p.usb_serial) +
                      (p.usb_product.empty() ? "" : ", " + p.usb_product) + ")";
  return s;
}

}  // namespace

Result<std::vector<SerialPortInfo>> list_serial_ports() {
  sp_port** ports = nullptr;
  const sp_return rc = sp_list_ports(&ports);
  if (rc != SP_OK) {
    char* msg = sp_last_error_message();
    std::string text = msg ? msg : "unknown error";
    if (msg) sp_free_error_message(msg);
    return make_error(HalError::Code::kIo, "listing serial ports failed (libserialport: " + text + ")");
  }
  std::vector<SerialPortInfo> out;
  for (int i = 0; ports[i]; ++i) {
    sp_port* p = ports[i];
    SerialPortInfo info;
    info.name = str_or_empty(sp_get_port_name(p));
    info.description = str_or_empty(sp_get_port_description(p));
    switch (sp_get_port_transport(p)) {
      case SP_TRANSPORT_USB: info.transport = "usb"; break;
      case SP_TRANSPORT_BLUETOOTH: info.transport = "bluetooth"; break;
      default: info.transport = "native"; break;
    }
    if (sp_get_port_transport(p) == SP_TRANSPORT_USB) {
      int vid = 0, pid = 0;
      if (sp_get_port_usb_vid_pid(p, &vid, &pid) == SP_OK) {
        info.usb_vid = vid;
        info.usb_pid = pid;
      }
      info.usb_serial = str_or_empty(sp_get_port_usb_serial(p));
      info.usb_manufacturer = str_or_empty(sp_get_port_usb_manufacturer(p));
      info.usb_product = str_or_empty(sp_get_port_usb_product(p));
    }
    out.push_back(std::move(info));
  }
  sp_free_port_list(ports);
  return out;
}

std::string describe(const UsbSerialIdentity& id) {
  std::string s;
  if (id.usb_vid) s += "vid " + hex4(*id.usb_vid);
  if (id.usb_pid) s += (s.empty() ? "" : " ") + std::string("pid ") + hex4(*id.usb_pid);
  if (!id.usb_serial.empty()) s += (s.empty() ? "" : " ") + std::string("serial ") + id.usb_serial;
  return s.empty() ? "any USB serial port" : s;
}

Result<std::string> resolve_serial_port(const UsbSerialIdentity& identity, const std::vector<SerialPortInfo>& ports) {
  std::vector<const SerialPortInfo*> hits;
  for (const auto& p : ports)
    if (matches(identity, p)) hits.push_back(&p);
  if (hits.size() == 1) return hits.front()->name;
  if (hits.empty()) {
    std::string usb;
    for (const auto& p : ports)
      if (p.usb_vid) usb += (usb.empty() ? "" : "; ") + port_line(p);
    return make_error(HalError::Code::kNotFound,
                      "no serial port matches USB " + describe(identity) + "; USB serial ports present: " +
                          (usb.empty() ? "none" : usb) + " (is the adapter plugged in? `--list-serial-ports` lists them)");
  }
  std::string list;
  for (const auto* p : hits) list += (list.empty() ? "" : "; ") + port_line(*p);
  return make_error(HalError::Code::kInvalidConfig, std::to_string(hits.size()) + " serial ports match USB " +
                                                        describe(identity) + ": " + list +
                                                        "; add usb_serial to the config to pick one");
}

Result<std::string> resolve_serial_port(const UsbSerialIdentity& identity) {
  auto ports = list_serial_ports();
  if (!ports) return ports.error();
  return resolve_serial_port(identity, *ports);
}

nlohmann::json serial_ports_to_json(const std::vector<SerialPortInfo>& ports) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& p : ports) {
    nlohmann::json j = {{"name", p.name}, {"description", p.description}, {"transport", p.transport}};
    if (p.usb_vid) {
      j["usb_vid"] = hex4(*p.usb_vid);
      j["usb_pid"] = hex4(p.usb_pid.value_or(0));
      j["usb_serial"] = p.usb_serial;
      j["usb_manufacturer"] = p.usb_manufacturer;
      j["usb_product"] = p.usb_product;
    }
    arr.push_back(std::move(j));
  }
  return arr;
}

}  // namespace tf::hal
