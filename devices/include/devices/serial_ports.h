#pragma once
// Serial port discovery through libserialport, and the lookup a bench file uses to name a port
// so that it survives /dev/ttyUSBn renumbering: `usb-serial:<SERIAL>` picks the USB adapter by
// its serial number. The lookup runs against a PortLister, so it is tested with a fake listing.

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"

namespace sb::devices {

enum class PortTransport { Native, Usb, Bluetooth, Unknown };

std::string_view toString(PortTransport transport) noexcept;

struct SerialPortInfo {
  std::string name;         // "/dev/ttyUSB0"
  std::string description;  // libserialport's human-readable description
  PortTransport transport = PortTransport::Unknown;
  std::optional<int> usbVendorId;  // USB only
  std::optional<int> usbProductId;
  std::string manufacturer;  // USB only, "" when unknown
  std::string product;
  std::string usbSerial;

  // One line for `starbench ports`: "/dev/ttyUSB0  usb 0403:6001 FTDI FT232R serial=A50285BI".
  std::string describe() const;
};

class PortLister {
 public:
  virtual ~PortLister() = default;
  // Io when the system cannot be asked; an empty list is not an error.
  virtual Result<std::vector<SerialPortInfo>> list() = 0;
};

// The machine's ports, through libserialport.
std::unique_ptr<PortLister> makeSystemPortLister();

inline constexpr std::string_view kUsbSerialPrefix = "usb-serial:";

// A device path is returned as it is (a pty symlink is not listed by libserialport, and need
// not be); `usb-serial:<SERIAL>` is looked up: NotFound listing what exists, Config when two
// ports share the serial (naming both), InvalidArgument for an empty spec or serial.
Result<std::string> resolvePort(std::string_view spec, PortLister& lister);

}  // namespace sb::devices
