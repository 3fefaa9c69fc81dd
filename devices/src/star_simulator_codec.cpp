#include "devices/star_simulator_codec.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>

namespace sb::devices::star_simulator_codec {
namespace {

namespace icd = star_simulator_icd;

constexpr std::string_view kDevice = kDialect.device;

tl::unexpected<Error> refuse(int code, std::string message) {
  return fail(Errc::DeviceRefused, std::move(message), code);
}

std::string centiText(int centi) {
  const int magnitude = centi < 0 ? -centi : centi;
  char text[32];
  std::snprintf(text, sizeof text, "%s%d.%02d", centi < 0 ? "-" : "", magnitude / 100, magnitude % 100);
  return text;
}

Result<std::string_view> replyBody(std::string_view reply, std::string_view command) {
  return ascii::replyBody(kDialect, reply, command);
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
    return tl::unexpected(ascii::unknownCommand(line));
  }
  if (auto count = ascii::expectParamCount(line, paramCount(command.kind)); !count) {
    return tl::unexpected(count.error());
  }
  switch (command.kind) {
    case CommandKind::SetMagnitude: {
      // Rounded exactly in decimal first, then range-checked: "8.004" is 8.00 and accepted.
      auto centi = ascii::parseScaled(line.params[0], 2, 1'000'000'000'000LL);
      if (!centi) return tl::unexpected(centi.error());
      if (*centi < icd::kMinMagnitudeCenti || *centi > icd::kMaxMagnitudeCenti) {
        return refuse(ascii::kDataOutOfRange, "MAG " + line.params[0] + " is outside -1.00 .. 8.00");
      }
      command.magnitudeCenti = static_cast<int>(*centi);
      break;
    }
    case CommandKind::SetBand: {
      auto lo = ascii::parseWholeNumber(line.params[0], icd::kMinBandNm, icd::kMaxBandNm);
      if (!lo) return tl::unexpected(lo.error());
      auto hi = ascii::parseWholeNumber(line.params[1], icd::kMinBandNm, icd::kMaxBandNm);
      if (!hi) return tl::unexpected(hi.error());
      if (*lo >= *hi) {
        return refuse(ascii::kDataOutOfRange, "BAND " + line.params[0] + "," + line.params[1] +
                                                  ": the lower edge must be below the upper");
      }
      command.band = SpectralBand{static_cast<int>(*lo), static_cast<int>(*hi)};
      break;
    }
    case CommandKind::SetLamp: {
      auto on = ascii::parseOnOff(line, line.params[0]);
      if (!on) return tl::unexpected(on.error());
      command.on = *on;
      break;
    }
    default:
      break;
  }
  return std::optional<Command>{command};
}

}  // namespace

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
    case CommandKind::SetMagnitude: {
      // Appended, not "MAG " + std::string&& (GCC 12's -Wrestrict false positive at -O3).
      std::string text = "MAG ";
      text += centiText(command.magnitudeCenti);
      return text;
    }
    case CommandKind::QueryMagnitude:
      return "MAG?";
    case CommandKind::SetBand: {
      std::string text = "BAND ";
      text += std::to_string(command.band.loNm);
      text += ',';
      text += std::to_string(command.band.hiNm);
      return text;
    }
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
  if (!lo || !hi || *lo < icd::kMinBandNm || *hi > icd::kMaxBandNm || *lo >= *hi) {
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

Result<std::optional<Command>> parseCommandLine(std::string_view line) {
  return ascii::parseCommandLineWith<Command>(line, toCommand);
}

std::string formatMagnitudeReply(int magnitudeCenti) {
  return ascii::replyLine(centiText(magnitudeCenti));
}

std::string formatMagnitudeReply(double magnitude) {
  return formatMagnitudeReply(magnitudeToCenti(magnitude).value_or(0));
}

std::string formatBandReply(const SpectralBand& band) {
  return ascii::replyLine(std::to_string(band.loNm) + "," + std::to_string(band.hiNm));
}

std::string formatLampReply(bool on) {
  return ascii::replyLine(on ? "ON" : "OFF");
}

std::string formatStatusReply(const StarSimulatorStatus& status) {
  return ascii::replyLine(std::to_string(status.bits()));
}

}  // namespace sb::devices::star_simulator_codec
