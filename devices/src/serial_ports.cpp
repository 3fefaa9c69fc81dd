#include "devices/serial_ports.h"

#include <fmt/format.h>
#include <libserialport.h>

namespace sb::devices {

std::string_view toString(PortTransport transport) noexcept {
  switch (transport) {
    case PortTransport::Native:
      return "native";
    case PortTransport::Usb:
      return "usb";
    case PortTransport::Bluetooth:
      return "bluetooth";
    case PortTransport::Unknown:
      break;
  }
  return "unknown";
}

std::string SerialPortInfo::describe() const {
  std::string line = fmt::format("{}  {}", name, toString(transport));
  if (usbVendorId && usbProductId) line += fmt::format(" {:04x}:{:04x}", *usbVendorId, *usbProductId);
  if (!manufacturer.empty()) line += " " + manufacturer;
  if (!product.empty()) line += " " + product;
  if (!usbSerial.empty()) line += " serial=" + usbSerial;
  if (!description.empty()) line += " (" + description + ")";
  return line;
}

namespace {

std::string text(const char* s) {
  return s ? std::string(s) : std::string();
}

class LibSerialPortLister final : public PortLister {
 public:
  Result<std::vector<SerialPortInfo>> list() override {
    sp_port** ports = nullptr;
    if (sp_list_ports(&ports) != SP_OK) {
      char* message = sp_last_error_message();
      std::string why = text(message);
      sp_free_error_message(message);
      return fail(Errc::Io, "serial port listing failed: " + why);
    }
    std::vector<SerialPortInfo> result;
    for (sp_port** p = ports; *p != nullptr; ++p) {
      SerialPortInfo info;
      info.name = text(sp_get_port_name(*p));
      info.description = text(sp_get_port_description(*p));
      switch (sp_get_port_transport(*p)) {
        case SP_TRANSPORT_NATIVE:
          info.transport = PortTransport::Native;
          break;
        case SP_TRANSPORT_USB:
          info.transport = PortTransport::Usb;
          break;
        case SP_TRANSPORT_BLUETOOTH:
          info.transport = PortTransport::Bluetooth;
          break;
      }
      if (info.transport == PortTransport::Usb) {
        int vid = 0;
        int pid = 0;
        if (sp_get_port_usb_vid_pid(*p, &vid, &pid) == SP_OK) {
          info.usbVendorId = vid;
          info.usbProductId = pid;
        }
        info.manufacturer = text(sp_get_port_usb_manufacturer(*p));
        info.product = text(sp_get_port_usb_product(*p));
        info.usbSerial = text(sp_get_port_usb_serial(*p));
      }
      result.push_back(std::move(info));
    }
    sp_free_port_list(ports);
    return result;
  }
};

std::string listing(const std::vector<SerialPortInfo>& ports) {
  if (ports.empty()) return "no serial ports on this machine";
  std::string out = "ports present:";
  for (const auto& port : ports) {
    out += " " + port.name;
    if (!port.usbSerial.empty()) out += " (serial " + port.usbSerial + ")";
    out += ";";
  }
  out.pop_back();
  return out;
}

}  // namespace

std::unique_ptr<PortLister> makeSystemPortLister() {
  return std::make_unique<LibSerialPortLister>();
}

Result<std::string> resolvePort(std::string_view spec, PortLister& lister) {
  if (spec.empty()) return fail(Errc::InvalidArgument, "serial port: empty port name");
  if (!spec.starts_with(kUsbSerialPrefix)) return std::string(spec);
  const std::string serial(spec.substr(kUsbSerialPrefix.size()));
  if (serial.empty())
    return fail(Errc::InvalidArgument,
                "serial port '" + std::string(spec) + "': no serial number after 'usb-serial:'");

  auto ports = lister.list();
  if (!ports) return tl::unexpected(ports.error());
  std::vector<const SerialPortInfo*> matches;
  for (const auto& port : *ports) {
    if (port.usbSerial == serial) matches.push_back(&port);
  }
  if (matches.empty()) {
    return fail(Errc::NotFound, "serial port '" + std::string(spec) + "': no USB adapter with that serial; " +
                                    listing(*ports));
  }
  if (matches.size() > 1) {
    std::string names;
    for (const auto* port : matches) names += (names.empty() ? "" : " and ") + port->name;
    return fail(Errc::Config,
                "serial port '" + std::string(spec) + "' is ambiguous: " + names + " share that serial");
  }
  return matches.front()->name;
}

}  // namespace sb::devices
