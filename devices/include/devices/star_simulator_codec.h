#pragma once
// The star simulator's ASCII dialect (../shared/protocols/star-simulator.md), both sides: the
// host formats commands and parses replies; the simulated star simulator parses command lines and
// formats replies. What both ASCII ICDs share (OK, ERR, *IDN?, SYST:ERR?) is ascii_line.h's,
// called with kDialect; the ICD's numbers are star_simulator_icd.h's. Pure: strings in, values
// out. Same conventions as turntable_codec.h; docs/protocols.md lists the choices made where the
// ICD is silent.

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "analysis/result.h"
#include "devices/ascii_line.h"
#include "devices/star_simulator.h"
#include "devices/star_simulator_icd.h"

namespace sb::devices::star_simulator_codec {

// The star simulator's own error codes with the ICD's texts; both are faults on the host.
inline constexpr std::array<ascii::DeviceError, 2> kOwnErrors{{
    {star_simulator_icd::kLampFailure, "Lamp failure", true},
    {star_simulator_icd::kOverTemperature, "Over temperature", true},
}};
inline constexpr ascii::Dialect kDialect{"star simulator", kOwnErrors};

// Rounds a magnitude to 0.01, half away from zero, as the controller does: through its 6-decimal
// text, so that 2.345 (stored as 2.34499999...) rounds like the 2.345 a person typed, to 2.35.
// nullopt for a non-finite or absurdly large value.
std::optional<int> magnitudeToCenti(double magnitude);

enum class CommandKind {
  Identify,        // *IDN?
  Reset,           // *RST
  ErrorQuery,      // SYST:ERR?
  SetMagnitude,    // MAG <mv>          (magnitudeCenti)
  QueryMagnitude,  // MAG?
  SetBand,         // BAND <lo>,<hi>    (band)
  QueryBand,       // BAND?
  SetLamp,         // LAMP ON|OFF       (on)
  QueryLamp,       // LAMP?
  QueryStatus,     // STAT?
};

bool isSetting(CommandKind kind);

struct Command {
  CommandKind kind = CommandKind::Identify;
  int magnitudeCenti = 0;  // SetMagnitude: already rounded, e.g. 235 for "2.345"
  SpectralBand band;       // SetBand
  bool on = false;         // SetLamp
  double magnitude() const { return magnitudeCenti / 100.0; }
  friend bool operator==(const Command&, const Command&) = default;

  static Command query(CommandKind k) {
    Command c;
    c.kind = k;
    return c;
  }
  static Command identify() { return query(CommandKind::Identify); }
  static Command reset() { return query(CommandKind::Reset); }
  static Command errorQuery() { return query(CommandKind::ErrorQuery); }
  // The magnitude is rounded by magnitudeToCenti(); formatSetMagnitude refuses a non-finite one.
  static Command setMagnitudeCenti(int centi) {
    Command c = query(CommandKind::SetMagnitude);
    c.magnitudeCenti = centi;
    return c;
  }
  static Command setBand(SpectralBand b) {
    Command c = query(CommandKind::SetBand);
    c.band = b;
    return c;
  }
  static Command setLamp(bool lampOn) {
    Command c = query(CommandKind::SetLamp);
    c.on = lampOn;
    return c;
  }
};

// ---- host side ----

// "MAG 2.35\n", "BAND 560,820\n", "LAMP ON\n" ... Values are sent as given; ranges are the
// device's to refuse (-222).
std::string formatCommand(const Command& command);
// MAG from a double: rounded with magnitudeToCenti(); non-finite is InvalidArgument.
Result<std::string> formatSetMagnitude(double magnitude);
std::string describe(const Command& command);  // the line without LF, for messages

// Reply parsers (with or without CR LF). ERR replies are Errc::DeviceRefused (Errc::DeviceFault
// for 301, 302) with Error::deviceCode; anything else unexpected is Errc::Protocol. OK, *IDN? and
// SYST:ERR? replies: ascii::parseOkReply(kDialect, ...) and its siblings.
Result<double> parseMagnitudeReply(std::string_view reply);            // %.2f, -1.00 .. 8.00
Result<SpectralBand> parseBandReply(std::string_view reply);           // %d,%d, 400 <= lo < hi <= 1000
Result<bool> parseLampReply(std::string_view reply);                   // ON / OFF
Result<StarSimulatorStatus> parseStatusReply(std::string_view reply);  // 0 .. 15

// ---- device side ----

// nullopt: empty line, no reply. Refusals carry -100 / -108 / -222 in Error::deviceCode.
Result<std::optional<Command>> parseCommandLine(std::string_view line);

// Replies, CR LF terminated (OK, ERR, *IDN? and SYST:ERR?: ascii::formatOkReply() and its siblings).
std::string formatMagnitudeReply(int magnitudeCenti);   // %.2f
std::string formatMagnitudeReply(double magnitude);     // rounded as magnitudeToCenti()
std::string formatBandReply(const SpectralBand& band);  // %d,%d
std::string formatLampReply(bool on);                   // ON / OFF
std::string formatStatusReply(const StarSimulatorStatus& status);

}  // namespace sb::devices::star_simulator_codec
