#pragma once
// A wire trace of one link: a ByteTransport decorator that passes every call through to the
// transport it owns and writes a line for every byte moved, both ways, and for every open, close
// and broken read or write, stamped with the time since the first open() on the given clock
// (the bench's clock, so an in-process simulated bench traces on simulated time). The idea of EPICS
// asyn's per-port trace mask; switched on per instrument in the bench file (`trace = true`,
// docs/transports.md). Timeouts with nothing read are not traced: a driver polls on them.
//
// Lines: "turntable +0.001234 s > \"*IDN?\\n\"" (Text) or "sensor +0.200000 s < 55 aa 01 ..." (Hex).
// Same thread rules as the wrapped transport; `write` is called on the caller's thread.

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "devices/clock.h"
#include "devices/transport.h"

namespace sb::devices {

enum class TraceFormat {
  Text,  // ASCII links: printable bytes as they are, the rest escaped (\r \n \t \\ \" \xNN)
  Hex,   // binary links (the sensor's frames): two hex digits a byte
};

// Pure: how a chunk of bytes is written in a trace line.
std::string traceText(std::span<const std::uint8_t> bytes);  // quoted: "\"OK\\r\\n\""
std::string traceHex(std::span<const std::uint8_t> bytes);   // "55 aa 01"

using TraceWriter = std::function<void(const std::string& line)>;

class TracingTransport final : public ByteTransport {
 public:
  // `link` names the link in every line ("turntable"). Owns `inner`, borrows `clock`.
  TracingTransport(std::unique_ptr<ByteTransport> inner, const Clock& clock, std::string link,
                   TraceFormat format, TraceWriter write);

  Status open() override;
  void close() override;
  bool isOpen() const override { return inner_->isOpen(); }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) override;
  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) override;
  void discardInput() override { inner_->discardInput(); }
  // The wrapped transport's, so that drivers' messages read the same with the trace on.
  std::string describe() const override { return inner_->describe(); }

 private:
  void trace(const std::string& what);
  std::string show(std::span<const std::uint8_t> bytes) const;

  std::unique_ptr<ByteTransport> inner_;
  const Clock& clock_;
  std::string link_;
  TraceFormat format_;
  TraceWriter write_;
  std::optional<Nanos> since_;  // the first open(): time zero of the trace
};

}  // namespace sb::devices
