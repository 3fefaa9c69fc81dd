#include "devices/star_simulator_protocol.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace sb::devices::star_simulator_protocol {
namespace {

constexpr std::string_view kDevice = "star simulator";
constexpr std::array<int, 2> kFaultCodes{kLampFailure, kOverTemperature};

tl::unexpected<Error> refuse(int code, std::string message) {
  return fail(Errc::DeviceRefused, std::move(message), code);
}

std::string withCrLf(std::string text) {
  text += "\r\n";
  return text;
}

std::string centiText(int centi) {
  const int magnitude = centi < 0 ? -centi : centi;
  char text[32];
  std::snprintf(text, sizeof text, "%s%d.%02d", centi < 0 ? "-" : "", magnitude / 100, magnitude % 100);
  return text;
}

Result<std::string_view> replyBody(std::string_view reply, std::string_view command) {
  const std::string_view body = ascii::stripLineEnd(reply);
  if (body.substr(0, 3) == "ERR") {
    return tl::unexpected(ascii::deviceErrorFromReply(kDevice, command, body, &errorText, kFaultCodes));
  }
  return body;
}

std::size_t paramCount(CommandKind kind) {
  switch (kind) {
    case CommandKind::SetMagnitude:
    case CommandKind::SetLamp:
      return 1;
    case CommandKind::SetBand:
      return 2;
    default:
      return 0;
  }
}

Result<std::optional<Command>> toCommand(const ascii::CommandLine& line) {
  Command command;
  const std::string& h = line.header;
  const bool q = line.query;
  if (h == "*IDN" && q) {
    command.kind = CommandKind::Identify;
  } else if (h == "*RST" && !q) {
    command.kind = CommandKind::Reset;
  } else if (h == "SYST:ERR" && q) {
    command.kind = CommandKind::ErrorQuery;
  } else if (h == "MAG") {
    command.kind = q ? CommandKind::QueryMagnitude : CommandKind::SetMagnitude;
  } else if (h == "BAND") {
    command.kind = q ? CommandKind::QueryBand : CommandKind::SetBand;
  } else if (h == "LAMP") {
    command.kind = q ? CommandKind::QueryLamp : CommandKind::SetLamp;
  } else if (h == "STAT" && q) {
    command.kind = CommandKind::QueryStatus;
  } else {
    return refuse(ascii::kCommandError, "unknown command '" + h + (q ? "?" : "") + "'");
  }
  const std::string name = h + (q ? "?" : "");
  if (line.params.size() != paramCount(command.kind)) {
    return refuse(ascii::kParameterNotAllowed, name + " takes " + std::to_string(paramCount(command.kind)) +
                                                   " parameter(s), got " +
                                                   std::to_string(line.params.size()));
  }
  switch (command.kind) {
    case CommandKind::SetMagnitude: {
      // Rounded exactly in decimal first, then range-checked: "8.004" is 8.00 and accepted.
      auto centi = ascii::parseScaled(line.params[0], 2, 1'000'000'000'000LL);
      if (!centi) return tl::unexpected(centi.error());
      if (*centi < kMinMagnitudeCenti || *centi > kMaxMagnitudeCenti) {
        return refuse(ascii::kDataOutOfRange, "MAG " + line.params[0] + " is outside -1.00 .. 8.00");
      }
      command.magnitudeCenti = static_cast<int>(*centi);
      break;
    }
    case CommandKind::SetBand: {
      auto lo = ascii::parseWholeNumber(line.params[0], kMinBandNm, kMaxBandNm);
      if (!lo) return tl::unexpected(lo.error());
      auto hi = ascii::parseWholeNumber(line.params[1], kMinBandNm, kMaxBandNm);
      if (!hi) return tl::unexpected(hi.error());
      if (*lo >= *hi) {
        return refuse(ascii::kDataOutOfRange, "BAND " + line.params[0] + "," + line.params[1] +
                                                  ": the lower edge must be below the upper");
      }
      command.band = SpectralBand{static_cast<int>(*lo), static_cast<int>(*hi)};
      break;
    }
    case CommandKind::SetLamp: {
      std::string upperP;
      for (char c : line.params[0])
        upperP.push_back((c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c);
      if (upperP == "ON") {
        command.on = true;
      } else if (upperP == "OFF") {
        command.on = false;
      } else {
        return refuse(ascii::kCommandError, "LAMP takes ON or OFF, got '" + line.params[0] + "'");
      }
      break;
    }
    default:
      break;
  }
  return std::optional<Command>{command};
}

}  // namespace

std::optional<std::string_view> errorText(int code) {
  switch (code) {
    case ascii::kNoError:
      return "No error";
    case ascii::kCommandError:
      return "Command error";
    case ascii::kParameterNotAllowed:
      return "Parameter not allowed";
    case ascii::kDataOutOfRange:
      return "Data out of range";
    case ascii::kQueueOverflow:
      return "Error queue overflow";
    case kLampFailure:
      return "Lamp failure";
    case kOverTemperature:
      return "Over temperature";
    default:
      return std::nullopt;
  }
}

std::optional<int> magnitudeToCenti(double magnitude) {
  if (!std::isfinite(magnitude) || std::fabs(magnitude) > 1e6) return std::nullopt;
  const auto centi = ascii::parseScaled(ascii::formatFixed(magnitude, 6), 2, 1'000'000'000LL);
  if (!centi) return std::nullopt;
  return static_cast<int>(*centi);
}

bool isSetting(CommandKind kind) {
  return kind == CommandKind::Reset || kind == CommandKind::SetMagnitude || kind == CommandKind::SetBand ||
         kind == CommandKind::SetLamp;
}

std::string describe(const Command& command) {
  switch (command.kind) {
    case CommandKind::Identify:
      return "*IDN?";
    case CommandKind::Reset:
      return "*RST";
    case CommandKind::ErrorQuery:
      return "SYST:ERR?";
    case CommandKind::SetMagnitude:
      return "MAG " + centiText(command.magnitudeCenti);
    case CommandKind::QueryMagnitude:
      return "MAG?";
    case CommandKind::SetBand:
      return "BAND " + std::to_string(command.band.loNm) + "," + std::to_string(command.band.hiNm);
    case CommandKind::QueryBand:
      return "BAND?";
    case CommandKind::SetLamp:
      return command.on ? "LAMP ON" : "LAMP OFF";
    case CommandKind::QueryLamp:
      return "LAMP?";
    case CommandKind::QueryStatus:
      return "STAT?";
  }
  return "";
}

std::string formatCommand(const Command& command) {
  return describe(command) + "\n";
}

Result<std::string> formatSetMagnitude(double magnitude) {
  const auto centi = magnitudeToCenti(magnitude);
  if (!centi) {
    return fail(Errc::InvalidArgument,
                "star simulator: MAG needs a finite magnitude, got " + std::to_string(magnitude));
  }
  return formatCommand(Command::setMagnitudeCenti(*centi));
}

Status parseOkReply(std::string_view reply, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  if (*body != "OK") return tl::unexpected(ascii::unexpectedReply(kDevice, command, "OK", *body));
  return {};
}

Result<double> parseMagnitudeReply(std::string_view reply) {
  auto body = replyBody(reply, "MAG?");
  if (!body) return tl::unexpected(body.error());
  const auto value = ascii::readFixed(*body, 2);
  if (!value || *value < -1.0 || *value > 8.0) {
    return tl::unexpected(ascii::unexpectedReply(kDevice, "MAG?", "a magnitude %.2f, -1.00 .. 8.00", *body));
  }
  return *value;
}

Result<SpectralBand> parseBandReply(std::string_view reply) {
  auto body = replyBody(reply, "BAND?");
  if (!body) return tl::unexpected(body.error());
  const std::size_t comma = body->find(',');
  std::optional<std::int64_t> lo;
  std::optional<std::int64_t> hi;
  if (comma != std::string_view::npos) {
    lo = ascii::readInteger(body->substr(0, comma));
    hi = ascii::readInteger(body->substr(comma + 1));
  }
  if (!lo || !hi || *lo < kMinBandNm || *hi > kMaxBandNm || *lo >= *hi) {
    return tl::unexpected(
        ascii::unexpectedReply(kDevice, "BAND?", "a band %d,%d with 400 <= lo < hi <= 1000", *body));
  }
  return SpectralBand{static_cast<int>(*lo), static_cast<int>(*hi)};
}

Result<bool> parseLampReply(std::string_view reply) {
  auto body = replyBody(reply, "LAMP?");
  if (!body) return tl::unexpected(body.error());
  if (*body == "ON") return true;
  if (*body == "OFF") return false;
  return tl::unexpected(ascii::unexpectedReply(kDevice, "LAMP?", "ON or OFF", *body));
}

Result<StarSimulatorStatus> parseStatusReply(std::string_view reply) {
  auto body = replyBody(reply, "STAT?");
  if (!body) return tl::unexpected(body.error());
  const auto value = ascii::readInteger(*body);
  if (!value || *value < 0 || *value > 15) {
    return tl::unexpected(ascii::unexpectedReply(kDevice, "STAT?", "a status bit field %d, 0 .. 15", *body));
  }
  return StarSimulatorStatus::fromBits(static_cast<int>(*value));
}

Result<ascii::Identity> parseIdentityReply(std::string_view reply) {
  auto body = replyBody(reply, "*IDN?");
  if (!body) return tl::unexpected(body.error());
  auto identity = ascii::readIdentity(*body);
  if (!identity) {
    return tl::unexpected(
        ascii::unexpectedReply(kDevice, "*IDN?", "<vendor>,<model>,<serial>,<firmware>", *body));
  }
  return *identity;
}

Result<QueuedError> parseErrorQueueReply(std::string_view reply) {
  auto body = replyBody(reply, "SYST:ERR?");
  if (!body) return tl::unexpected(body.error());
  const auto codeText = ascii::readCodeText(*body);
  if (codeText) {
    const auto text = errorText(codeText->code);
    if (text && *text == codeText->text) return QueuedError{codeText->code, codeText->text};
  }
  return tl::unexpected(ascii::unexpectedReply(kDevice, "SYST:ERR?",
                                               "<code>,\"<text>\" with a code and text of the ICD", *body));
}

Result<std::optional<Command>> parseCommandLine(std::string_view line) {
  auto lexed = ascii::lexCommandLine(line);
  if (!lexed) return tl::unexpected(lexed.error());
  if (!*lexed) return std::optional<Command>{};
  return toCommand(**lexed);
}

std::string formatOkReply() {
  return "OK\r\n";
}

std::string formatErrorReply(int code) {
  const auto text = errorText(code);
  if (!text || code == ascii::kNoError) return formatErrorReply(ascii::kCommandError);
  return withCrLf("ERR " + ascii::formatCodeText(code, *text));
}

std::string formatErrorQueueReply(int code) {
  const auto text = errorText(code);
  if (!text) return formatErrorQueueReply(ascii::kCommandError);
  return withCrLf(ascii::formatCodeText(code, *text));
}

std::string formatMagnitudeReply(int magnitudeCenti) {
  return withCrLf(centiText(magnitudeCenti));
}

std::string formatMagnitudeReply(double magnitude) {
  return formatMagnitudeReply(magnitudeToCenti(magnitude).value_or(0));
}

std::string formatBandReply(const SpectralBand& band) {
  return withCrLf(std::to_string(band.loNm) + "," + std::to_string(band.hiNm));
}

std::string formatLampReply(bool on) {
  return withCrLf(on ? "ON" : "OFF");
}

std::string formatStatusReply(const StarSimulatorStatus& status) {
  return withCrLf(std::to_string(status.bits()));
}

std::string formatIdentityReply(const ascii::Identity& identity) {
  return withCrLf(ascii::formatIdentity(identity));
}

}  // namespace sb::devices::star_simulator_protocol
