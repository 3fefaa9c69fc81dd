#include "devices/tracing_transport.h"

#include <fmt/format.h>

#include <utility>

namespace sb::devices {

std::string traceText(std::span<const std::uint8_t> bytes) {
  std::string out = "\"";
  for (const std::uint8_t b : bytes) {
    switch (b) {
      case '\r':
        out += "\\r";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '"':
        out += "\\\"";
        break;
      default:
        if (b >= 0x20 && b < 0x7f) {
          out += static_cast<char>(b);
        } else {
          out += fmt::format("\\x{:02x}", b);
        }
    }
  }
  return out + '"';
}

std::string traceHex(std::span<const std::uint8_t> bytes) {
  std::string out;
  out.reserve(bytes.size() * 3);
  for (const std::uint8_t b : bytes) {
    if (!out.empty()) out += ' ';
    out += fmt::format("{:02x}", b);
  }
  return out;
}

TracingTransport::TracingTransport(std::unique_ptr<ByteTransport> inner, const Clock& clock, std::string link,
                                   TraceFormat format, TraceWriter write)
    : inner_(std::move(inner)),
      clock_(clock),
      link_(std::move(link)),
      format_(format),
      write_(std::move(write)) {}

void TracingTransport::trace(const std::string& what) {
  const Nanos now = clock_.now();
  if (!since_) since_ = now;
  const double seconds = std::chrono::duration<double>(now - *since_).count();
  write_(fmt::format("{} +{:.6f} s {}", link_, seconds, what));
}

std::string TracingTransport::show(std::span<const std::uint8_t> bytes) const {
  return format_ == TraceFormat::Hex ? traceHex(bytes) : traceText(bytes);
}

Status TracingTransport::open() {
  if (!since_) since_ = clock_.now();
  auto opened = inner_->open();
  trace(opened ? "open " + inner_->describe() : "open failed: " + opened.error().message);
  return opened;
}

void TracingTransport::close() {
  const bool wasOpen = inner_->isOpen();
  inner_->close();
  if (wasOpen) trace("close");
}

Result<std::size_t> TracingTransport::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  auto n = inner_->read(buffer, timeout);
  if (n) {
    trace("< " + show(buffer.first(*n)));
  } else if (n.error().code != Errc::Timeout) {
    trace("read failed: " + n.error().describe());
  }
  return n;
}

Status TracingTransport::writeAll(std::span<const std::uint8_t> data, Nanos timeout) {
  auto written = inner_->writeAll(data, timeout);
  // The bytes as offered: on a failed write some of them may not have left.
  trace((written ? "> " : "> (failed: " + written.error().describe() + ") ") + show(data));
  return written;
}

}  // namespace sb::devices
