#include "devices/serial_ports.h"

#include <gtest/gtest.h>

namespace sb::devices {
namespace {

class FakeLister final : public PortLister {
 public:
  explicit FakeLister(std::vector<SerialPortInfo> ports) : ports_(std::move(ports)) {}
  Result<std::vector<SerialPortInfo>> list() override {
    ++calls;
    if (failing) return fail(Errc::Io, "listing broke");
    return ports_;
  }
  int calls = 0;
  bool failing = false;

 private:
  std::vector<SerialPortInfo> ports_;
};

SerialPortInfo usbPort(std::string name, std::string serial) {
  SerialPortInfo info;
  info.name = std::move(name);
  info.transport = PortTransport::Usb;
  info.usbVendorId = 0x0403;
  info.usbProductId = 0x6001;
  info.manufacturer = "FTDI";
  info.product = "FT232R";
  info.usbSerial = std::move(serial);
  return info;
}

SerialPortInfo nativePort(std::string name) {
  SerialPortInfo info;
  info.name = std::move(name);
  info.transport = PortTransport::Native;
  return info;
}

TEST(ResolvePort, PathIsReturnedWithoutListing) {
  FakeLister lister({});
  auto port = resolvePort("/tmp/starbench-1/turntable", lister);
  ASSERT_TRUE(port) << port.error().message;
  EXPECT_EQ(*port, "/tmp/starbench-1/turntable");
  EXPECT_EQ(lister.calls, 0);
}

TEST(ResolvePort, EmptySpecAndEmptySerialAreRefused) {
  FakeLister lister({usbPort("/dev/ttyUSB0", "")});
  auto empty = resolvePort("", lister);
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.error().code, Errc::InvalidArgument);
  auto noSerial = resolvePort("usb-serial:", lister);
  ASSERT_FALSE(noSerial);
  EXPECT_EQ(noSerial.error().code, Errc::InvalidArgument);
  EXPECT_NE(noSerial.error().message.find("no serial number"), std::string::npos);
}

TEST(ResolvePort, NoPortAtAllSaysSo) {
  FakeLister lister({});
  auto port = resolvePort("usb-serial:A50285BI", lister);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().code, Errc::NotFound);
  EXPECT_NE(port.error().message.find("A50285BI"), std::string::npos);
  EXPECT_NE(port.error().message.find("no serial ports"), std::string::npos);
}

TEST(ResolvePort, OneMatchingAdapterIsFound) {
  FakeLister lister({nativePort("/dev/ttyS0"), usbPort("/dev/ttyUSB3", "A50285BI")});
  auto port = resolvePort("usb-serial:A50285BI", lister);
  ASSERT_TRUE(port) << port.error().message;
  EXPECT_EQ(*port, "/dev/ttyUSB3");
}

TEST(ResolvePort, SerialMatchIsExactNotPrefix) {
  FakeLister lister({usbPort("/dev/ttyUSB0", "A50285BIX"), usbPort("/dev/ttyUSB1", "A50285BI")});
  auto port = resolvePort("usb-serial:A50285BI", lister);
  ASSERT_TRUE(port) << port.error().message;
  EXPECT_EQ(*port, "/dev/ttyUSB1");
}

TEST(ResolvePort, TwoAdaptersWithTheSameSerialAreAmbiguousNamingBoth) {
  FakeLister lister(
      {usbPort("/dev/ttyUSB0", "CLONE"), nativePort("/dev/ttyS0"), usbPort("/dev/ttyUSB1", "CLONE")});
  auto port = resolvePort("usb-serial:CLONE", lister);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().code, Errc::Config);
  EXPECT_NE(port.error().message.find("ambiguous"), std::string::npos);
  EXPECT_NE(port.error().message.find("/dev/ttyUSB0"), std::string::npos);
  EXPECT_NE(port.error().message.find("/dev/ttyUSB1"), std::string::npos);
}

TEST(ResolvePort, NotFoundListsWhatExists) {
  FakeLister lister({nativePort("/dev/ttyS0"), usbPort("/dev/ttyUSB0", "OTHER")});
  auto port = resolvePort("usb-serial:WANTED", lister);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().code, Errc::NotFound);
  const std::string& message = port.error().message;
  EXPECT_NE(message.find("WANTED"), std::string::npos);
  EXPECT_NE(message.find("/dev/ttyS0"), std::string::npos);
  EXPECT_NE(message.find("/dev/ttyUSB0 (serial OTHER)"), std::string::npos);
}

TEST(ResolvePort, ListingFailureIsPassedOn) {
  FakeLister lister({});
  lister.failing = true;
  auto port = resolvePort("usb-serial:X", lister);
  ASSERT_FALSE(port);
  EXPECT_EQ(port.error().code, Errc::Io);
}

TEST(SerialPortInfo, DescribeNamesUsbIdentity) {
  EXPECT_EQ(usbPort("/dev/ttyUSB0", "A5").describe(), "/dev/ttyUSB0  usb 0403:6001 FTDI FT232R serial=A5");
  EXPECT_EQ(nativePort("/dev/ttyS0").describe(), "/dev/ttyS0  native");
  EXPECT_EQ(toString(PortTransport::Bluetooth), "bluetooth");
}

TEST(SystemPortLister, ListsWithoutFailingOnThisMachine) {
  auto lister = makeSystemPortLister();
  auto ports = lister->list();
  ASSERT_TRUE(ports) << ports.error().message;
  for (const auto& port : *ports) EXPECT_FALSE(port.name.empty());
}

}  // namespace
}  // namespace sb::devices
