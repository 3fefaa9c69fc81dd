#pragma once
// What the two ASCII instrument protocols (turntable.md, star-simulator.md) share: the line
// splitter both sides read with, the command-line lexer and number syntax the device side parses
// with, the strict reply-format checks the host side parses with, the replies every SCPI-like
// device has (OK, ERR, *IDN?, SYST:ERR?) for a Dialect, and the SCPI-style error queue the
// simulated instruments keep. All pure: no I/O, no threads, no clock. docs/protocols.md lists
// every choice made here where the ICDs are silent.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"

namespace sb::devices::ascii {

// Both ICDs: "a line longer than 256 bytes is discarded up to its LF and answered with ERR -100".
// The length counts the line's content, without its LF and without the CR ignored before it.
inline constexpr std::size_t kMaxLineBytes = 256;

// The same codes and texts exist in both ICDs.
inline constexpr int kNoError = 0;
inline constexpr int kCommandError = -100;
inline constexpr int kParameterNotAllowed = -108;
inline constexpr int kDataOutOfRange = -222;
inline constexpr int kQueueOverflow = -350;

struct Line {
  std::string text;         // without LF, without the CR before it; empty when overLength
  bool overLength = false;  // the line was longer than the limit; its bytes were discarded
  friend bool operator==(const Line&, const Line&) = default;
};

// Accumulates a byte stream and cuts it into lines at LF. Over-length lines are not buffered:
// their bytes are dropped as they arrive and the line is reported once, when its LF comes, so
// the device can answer it with -100 and stay in step with the host.
class LineSplitter {
 public:
  explicit LineSplitter(std::size_t maxLineBytes = kMaxLineBytes) : maxLineBytes_(maxLineBytes) {}

  // Appends the complete lines found in `bytes` to `out`.
  void feed(std::string_view bytes, std::vector<Line>& out);
  std::vector<Line> feed(std::string_view bytes) {
    std::vector<Line> out;
    feed(bytes, out);
    return out;
  }
  void feed(std::span<const std::uint8_t> bytes, std::vector<Line>& out) {
    feed(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), out);
  }

  // Bytes of an unfinished line held back (0 while an over-length line is being discarded).
  std::size_t pendingBytes() const { return pending_.size(); }
  bool discarding() const { return discarding_; }
  // Forgets any unfinished line (the host's "discard all input" after a timeout).
  void reset() {
    pending_.clear();
    discarding_ = false;
  }

 private:
  std::size_t maxLineBytes_;
  std::string pending_;
  bool discarding_ = false;
};

// A device-side command line cut into its parts: HEADER[?] [param{,param}].
struct CommandLine {
  std::string header;  // upper-cased, without the trailing '?'
  bool query = false;
  std::vector<std::string> params;  // trimmed of blanks, never empty strings
  // The header as the ICD writes it, for messages: "AX1:POS?", "LAMP".
  std::string name() const { return query ? header + "?" : header; }
};

// Lexes one received line as LineSplitter yields it (LF and the CR before it removed; any other
// CR is a control byte, -100). nullopt
// means "an empty line: no reply". Errors carry the ICD code in Error::deviceCode (-100: over
// length, ';', control or non-ASCII bytes, blank-only line, empty parameter).
Result<std::optional<CommandLine>> lexCommandLine(std::string_view line);

// A codec's parseCommandLine: lexes `line` and hands a non-empty one to `toCommand`, the
// dialect's own reading (const CommandLine& -> Result<std::optional<Command>>).
template <class Command, class ToCommand>
Result<std::optional<Command>> parseCommandLineWith(std::string_view line, ToCommand&& toCommand) {
  auto lexed = lexCommandLine(line);
  if (!lexed) return tl::unexpected(lexed.error());
  if (!*lexed) return std::optional<Command>{};
  return toCommand(**lexed);
}

// Device side, after the header is known: -108 unless the line has exactly `count` parameters.
Status expectParamCount(const CommandLine& line, std::size_t count);
// An unknown header, or one in a form the ICD does not list: -100 naming it.
Error unknownCommand(const CommandLine& line);
// An ON / OFF parameter, any case; anything else is -100 naming the command.
Result<bool> parseOnOff(const CommandLine& line, const std::string& param);

// The ICDs' number syntax: decimal, '.' as point, optional sign and exponent, e.g. "-1.5e-3",
// "+2", ".5", "3.". Anything else is -100; nan, inf and values that overflow a double are -222.
// Values too small for a double read as (signed) zero.
Result<double> parseNumber(std::string_view text);

// The same syntax, rounded exactly in decimal (not through a double) to `decimals` places, half
// away from zero, as a scaled integer: parseScaled("2.345", 2) == 235. Values whose scaled
// magnitude exceeds `maxAbs` are -222 (so is nan/inf), bad syntax -100.
Result<std::int64_t> parseScaled(std::string_view text, int decimals, std::int64_t maxAbs);

// A number that must be a whole number ("200", "2e2", "200.0"); a fraction is -222.
Result<std::int64_t> parseWholeNumber(std::string_view text, std::int64_t minValue, std::int64_t maxValue);

// printf("%.*f") with -0 printed as 0 (a device never reports "-0.000000").
std::string formatFixed(double value, int decimals);

// Host-side strict format checks: exactly what printf("%.<decimals>f") / printf("%d") produce
// (optional '-', no '+', no leading zeros, exactly `decimals` digits after the point).
std::optional<double> readFixed(std::string_view text, int decimals);
std::optional<std::int64_t> readInteger(std::string_view text);

struct Identity {
  std::string vendor;
  std::string model;
  std::string serial;
  std::string firmware;
  friend bool operator==(const Identity&, const Identity&) = default;
};

// "<vendor>,<model>,<serial>,<firmware>": four non-empty printable fields, no quotes.
std::optional<Identity> readIdentity(std::string_view text);
std::string formatIdentity(const Identity& identity);

// `<code>,"<text>"` as in SYST:ERR? replies and after "ERR ": a printf-%d code, a comma, and a
// double-quoted text without quotes inside. Checking code and text against an ICD's table is the
// caller's.
struct CodeText {
  int code = 0;
  std::string text;
  friend bool operator==(const CodeText&, const CodeText&) = default;
};
std::optional<CodeText> readCodeText(std::string_view text);
// `<code>,"<text>"` (no line end).
std::string formatCodeText(int code, std::string_view text);

// What sets one ASCII ICD apart in the parts both share: the device's name (the first word of
// every message) and its own error codes beyond the shared ones above. The codecs define one each
// (turntable_codec.h, star_simulator_codec.h); the functions below serve both with it.
struct DeviceError {
  int code = 0;
  std::string_view text;  // exactly as the ICD's table spells it
  bool fault = false;     // host side: Errc::DeviceFault rather than Errc::DeviceRefused
};
struct Dialect {
  std::string_view device;
  std::span<const DeviceError> ownErrors;
};

// The ICD's text of a code (the shared codes, 0 "No error" among them, and the dialect's own);
// nullopt for a code the ICD does not list.
std::optional<std::string_view> errorText(const Dialect& dialect, int code);

// `code 203 "Emergency stop"`, for messages about a fault the host found itself (a status bit).
std::string describeCode(const Dialect& dialect, int code);

// ---- host side ----

// For a reply that starts with "ERR": a well-formed `ERR <code>,"<text>"` with a listed code
// (not 0) and its exact text is Errc::DeviceRefused, or Errc::DeviceFault for a fault code, with
// Error::deviceCode = code. Anything else is Errc::Protocol.
Error deviceErrorFromReply(const Dialect& dialect, std::string_view command, std::string_view reply);
// Errc::Protocol: "<device>: reply to '<command>' is not <expected>: '<reply>'".
Error unexpectedReply(std::string_view device, std::string_view command, std::string_view expected,
                      std::string_view reply);
// The reply without its line end, or the device error an ERR reply carries.
Result<std::string_view> replyBody(const Dialect& dialect, std::string_view reply, std::string_view command);
// Replies with or without their CR LF; `command` names the command in messages.
Status parseOkReply(const Dialect& dialect, std::string_view reply, std::string_view command);
Result<Identity> parseIdentityReply(const Dialect& dialect, std::string_view reply);  // *IDN?
// SYST:ERR?: `<code>,"<text>"` with a code and text of the ICD; code 0 is "No error".
Result<CodeText> parseErrorQueueReply(const Dialect& dialect, std::string_view reply);

// ---- device side: replies, CR LF terminated ----

std::string replyLine(std::string text);  // appends CR LF
std::string formatOkReply();              // "OK\r\n"
// "ERR -222,\"Data out of range\"\r\n"; a code the ICD does not list (or 0) is answered as -100.
std::string formatErrorReply(const Dialect& dialect, int code);
// "-222,\"Data out of range\"\r\n", "0,\"No error\"\r\n"; an unlisted code as -100.
std::string formatErrorQueueReply(const Dialect& dialect, int code);
std::string formatIdentityReply(const Identity& identity);

// Strips one trailing "\n" and then one "\r", so replies may be passed with or without CR LF.
std::string_view stripLineEnd(std::string_view text);

// The error queue behind SYST:ERR? (both ICDs: depth 16, overflow -350). As in SCPI, when a 17th
// error arrives the newest entry is replaced by -350 and further errors are dropped until the
// host reads one; so the queue always ends with the overflow marker it reports.
class ErrorQueue {
 public:
  static constexpr std::size_t kDepth = 16;
  void push(int code);
  // The oldest code, 0 when empty.
  int pop();
  std::size_t size() const { return codes_.size(); }
  void clear() { codes_.clear(); }

 private:
  std::deque<int> codes_;
};

}  // namespace sb::devices::ascii
