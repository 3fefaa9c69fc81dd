#pragma once
// The turntable controller's ASCII dialect (../shared/protocols/turntable.md), both sides: the
// host formats commands and parses replies; the simulated controller parses command lines and
// formats replies. What both ASCII ICDs share (OK, ERR, *IDN?, SYST:ERR?) is ascii_line.h's,
// called with kDialect; the ICD's numbers are turntable_icd.h's. Pure: strings in, values out.
// docs/protocols.md lists every choice made where the ICD is silent (decimals sent, whitespace,
// static range checks).

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "analysis/result.h"
#include "devices/ascii_line.h"
#include "devices/turntable.h"
#include "devices/turntable_icd.h"

namespace sb::devices::turntable_codec {

// The controller's own error codes with the ICD's texts; 201 and 203 are faults on the host.
inline constexpr std::array<ascii::DeviceError, 4> kOwnErrors{{
    {turntable_icd::kAxisInFault, "Axis in fault", true},
    {turntable_icd::kAxisNotEnabled, "Axis not enabled", false},
    {turntable_icd::kEmergencyStop, "Emergency stop", true},
    {turntable_icd::kNotAllowedWhileMoving, "Not allowed while moving", false},
}};
inline constexpr ascii::Dialect kDialect{"turntable", kOwnErrors};

// The codec checks the ICD's static parameter ranges (turntable_icd.h, -222); position limits
// need device state and are the controller's (simulator's) check.

// Decimals the host sends: POS at its resolution (0.00001 deg); the others as the controller
// reports them back, so a setting and its query read the same.
inline constexpr int kPositionDecimalsSent = 5;
inline constexpr int kPositionDecimalsReply = 6;  // POS?, TARG?
inline constexpr int kRateDecimals = 4;           // RATE, RATE?, ACC, ACC?, LIM?
inline constexpr int kWindowDecimals = 6;         // WIN, WIN?

enum class CommandKind {
  Identify,       // *IDN?
  Reset,          // *RST
  ErrorQuery,     // SYST:ERR?
  StopAll,        // STOP
  Enable,         // AXn:ENAB ON|OFF   (on)
  SetPosition,    // AXn:POS <deg>     (value)
  QueryPosition,  // AXn:POS?
  QueryTarget,    // AXn:TARG?
  SetRate,        // AXn:RATE <deg/s>  (value)
  QueryRate,      // AXn:RATE?
  SetAccel,       // AXn:ACC <deg/s^2> (value)
  QueryAccel,     // AXn:ACC?
  SetWindow,      // AXn:WIN <deg>     (value)
  QueryWindow,    // AXn:WIN?
  SetDwell,       // AXn:DWEL <ms>     (dwellMs)
  QueryDwell,     // AXn:DWEL?
  QueryLimits,    // AXn:LIM?
  QueryStatus,    // AXn:STAT?
  StopAxis,       // AXn:STOP
  ClearFault,     // AXn:CLR
};

// True for the AXn: commands.
bool hasAxis(CommandKind kind);
// True for commands answered with OK.
bool isSetting(CommandKind kind);

struct Command {
  CommandKind kind = CommandKind::Identify;
  Axis axis = Axis::Outer;  // AXn: commands only
  double value = 0.0;       // SetPosition / SetRate / SetAccel / SetWindow
  int dwellMs = 0;          // SetDwell
  bool on = false;          // Enable
  friend bool operator==(const Command&, const Command&) = default;

  static Command identify() { return {CommandKind::Identify}; }
  static Command reset() { return {CommandKind::Reset}; }
  static Command errorQuery() { return {CommandKind::ErrorQuery}; }
  static Command stopAll() { return {CommandKind::StopAll}; }
  static Command enable(Axis a, bool enabled) { return {CommandKind::Enable, a, 0.0, 0, enabled}; }
  static Command setPosition(Axis a, double deg) { return {CommandKind::SetPosition, a, deg}; }
  static Command setRate(Axis a, double degPerS) { return {CommandKind::SetRate, a, degPerS}; }
  static Command setAccel(Axis a, double degPerS2) { return {CommandKind::SetAccel, a, degPerS2}; }
  static Command setWindow(Axis a, double deg) { return {CommandKind::SetWindow, a, deg}; }
  static Command setDwell(Axis a, int ms) { return {CommandKind::SetDwell, a, 0.0, ms}; }
  // Any argument-free AXn: command (QueryPosition, StopAxis, ...).
  static Command forAxis(CommandKind k, Axis a) { return {k, a}; }
};

// ---- host side ----

// The line to send, LF-terminated ("AX1:POS 12.34500\n"). A non-finite value is refused
// (InvalidArgument); ranges are left to the controller, which answers -222.
Result<std::string> formatCommand(const Command& command);
// The command as it appears in messages: the line without its LF.
std::string describe(const Command& command);

// Reply parsers; `reply` is one reply line with or without its CR LF, `command` names the command
// in messages. An `ERR <code>,"<text>"` reply is Errc::DeviceRefused (Errc::DeviceFault for 201
// and 203) with Error::deviceCode = code; anything not in the expected format is Errc::Protocol
// naming the command and the offending text. OK, *IDN? and SYST:ERR? replies:
// ascii::parseOkReply(kDialect, ...) and its siblings.
Result<double> parseFixedReply(std::string_view reply, int decimals, std::string_view command);
Result<double> parsePositionReply(std::string_view reply, std::string_view command);  // POS?, TARG?
Result<double> parseRateReply(std::string_view reply, std::string_view command);      // RATE?, ACC?
Result<double> parseWindowReply(std::string_view reply, std::string_view command);    // WIN?
Result<int> parseDwellReply(std::string_view reply, std::string_view command);        // DWEL?, 0..10000
Result<AxisLimits> parseLimitsReply(std::string_view reply, std::string_view command);
Result<AxisStatus> parseStatusReply(std::string_view reply, std::string_view command);  // 0..63

// ---- controller side ----

// One received line (as LineSplitter yields it) as a typed command. nullopt: empty line, no reply.
// A refused line is Errc::DeviceRefused with Error::deviceCode -100 / -108 / -222, to be answered
// with ascii::formatErrorReply(kDialect, deviceCode) and queued.
Result<std::optional<Command>> parseCommandLine(std::string_view line);

// Replies, CR LF terminated (OK, ERR, *IDN? and SYST:ERR?: ascii::formatOkReply() and its siblings).
std::string formatPositionReply(double deg);              // %.6f
std::string formatRateReply(double value);                // %.4f (RATE?, ACC?)
std::string formatWindowReply(double deg);                // %.6f
std::string formatDwellReply(int ms);                     // %d
std::string formatLimitsReply(const AxisLimits& limits);  // %.4f,%.4f
std::string formatStatusReply(const AxisStatus& status);  // %d

}  // namespace sb::devices::turntable_codec
