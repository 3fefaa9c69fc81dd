#include "devices/turntable_codec.h"

#include <array>
#include <cmath>
#include <cstdint>

namespace sb::devices::turntable_codec {
namespace {

namespace icd = turntable_icd;

constexpr std::string_view kDevice = kDialect.device;

struct AxisKeyword {
  std::string_view keyword;
  std::optional<CommandKind> setting;  // form without '?'
  std::optional<CommandKind> query;    // form with '?'
};

constexpr std::array<AxisKeyword, 11> kAxisKeywords{{
    {"ENAB", CommandKind::Enable, std::nullopt},
    {"POS", CommandKind::SetPosition, CommandKind::QueryPosition},
    {"TARG", std::nullopt, CommandKind::QueryTarget},
    {"RATE", CommandKind::SetRate, CommandKind::QueryRate},
    {"ACC", CommandKind::SetAccel, CommandKind::QueryAccel},
    {"WIN", CommandKind::SetWindow, CommandKind::QueryWindow},
    {"DWEL", CommandKind::SetDwell, CommandKind::QueryDwell},
    {"LIM", std::nullopt, CommandKind::QueryLimits},
    {"STAT", std::nullopt, CommandKind::QueryStatus},
    {"STOP", CommandKind::StopAxis, std::nullopt},
    {"CLR", CommandKind::ClearFault, std::nullopt},
}};

std::string_view keywordOf(CommandKind kind) {
  for (const AxisKeyword& k : kAxisKeywords) {
    if (k.setting == kind || k.query == kind) return k.keyword;
  }
  return {};
}

// Parameters each command takes.
std::size_t paramCount(CommandKind kind) {
  switch (kind) {
    case CommandKind::Enable:
    case CommandKind::SetPosition:
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
    case CommandKind::SetWindow:
    case CommandKind::SetDwell:
      return 1;
    default:
      return 0;
  }
}

tl::unexpected<Error> refuse(int code, std::string message) {
  return fail(Errc::DeviceRefused, std::move(message), code);
}

// The ICD's static ranges for RATE, ACC and WIN: a value in (0, maxValue].
struct PositiveRange {
  double maxValue = 0.0;
  std::string_view what;
};

PositiveRange positiveRangeOf(CommandKind kind) {
  switch (kind) {
    case CommandKind::SetRate:
      return {icd::kMaxRateDegPerS, "rate"};
    case CommandKind::SetAccel:
      return {icd::kMaxAccelDegPerS2, "acceleration"};
    default:
      return {icd::kMaxWindowDeg, "window"};
  }
}

Result<double> positiveUpTo(const ascii::CommandLine& line, const std::string& text, PositiveRange range) {
  auto value = ascii::parseNumber(text);
  if (!value) return value;
  if (!(*value > 0.0 && *value <= range.maxValue)) {
    std::string message = line.name();
    message += ' ';
    message += range.what;
    message += ' ';
    message += text;
    message += " is outside 0 < value <= ";
    message += ascii::formatFixed(range.maxValue, 0);
    return refuse(ascii::kDataOutOfRange, std::move(message));
  }
  return value;
}

Result<std::optional<Command>> toCommand(const ascii::CommandLine& line) {
  Command command;
  const std::string& header = line.header;
  if (header == "*IDN" && line.query) {
    command.kind = CommandKind::Identify;
  } else if (header == "*RST" && !line.query) {
    command.kind = CommandKind::Reset;
  } else if (header == "SYST:ERR" && line.query) {
    command.kind = CommandKind::ErrorQuery;
  } else if (header == "STOP" && !line.query) {
    command.kind = CommandKind::StopAll;
  } else if (header.size() > 2 && header.compare(0, 2, "AX") == 0) {
    const std::size_t colon = header.find(':');
    if (colon == std::string::npos) return refuse(ascii::kCommandError, "unknown command '" + header + "'");
    const std::string axisText = header.substr(2, colon - 2);
    if (axisText == "1") {
      command.axis = Axis::Outer;
    } else if (axisText == "2") {
      command.axis = Axis::Inner;
    } else {
      return refuse(ascii::kCommandError, "unknown axis '" + axisText + "' (1 outer, 2 inner)");
    }
    const std::string_view keyword = std::string_view(header).substr(colon + 1);
    std::optional<CommandKind> kind;
    for (const AxisKeyword& k : kAxisKeywords) {
      if (k.keyword == keyword) kind = line.query ? k.query : k.setting;
    }
    if (!kind) return tl::unexpected(ascii::unknownCommand(line));
    command.kind = *kind;
  } else {
    return tl::unexpected(ascii::unknownCommand(line));
  }

  if (auto count = ascii::expectParamCount(line, paramCount(command.kind)); !count) {
    return tl::unexpected(count.error());
  }
  switch (command.kind) {
    case CommandKind::Enable: {
      auto on = ascii::parseOnOff(line, line.params[0]);
      if (!on) return tl::unexpected(on.error());
      command.on = *on;
      break;
    }
    case CommandKind::SetPosition: {
      auto value = ascii::parseNumber(line.params[0]);
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
    case CommandKind::SetWindow: {
      auto value = positiveUpTo(line, line.params[0], positiveRangeOf(command.kind));
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetDwell: {
      auto value = ascii::parseWholeNumber(line.params[0], 0, icd::kMaxDwellMs);
      if (!value) return tl::unexpected(value.error());
      command.dwellMs = static_cast<int>(*value);
      break;
    }
    default:
      break;
  }
  return std::optional<Command>{command};
}

Result<std::string_view> replyBody(std::string_view reply, std::string_view command) {
  return ascii::replyBody(kDialect, reply, command);
}

}  // namespace

bool hasAxis(CommandKind kind) {
  return kind != CommandKind::Identify && kind != CommandKind::Reset && kind != CommandKind::ErrorQuery &&
         kind != CommandKind::StopAll;
}

bool isSetting(CommandKind kind) {
  switch (kind) {
    case CommandKind::Reset:
    case CommandKind::StopAll:
    case CommandKind::Enable:
    case CommandKind::SetPosition:
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
    case CommandKind::SetWindow:
    case CommandKind::SetDwell:
    case CommandKind::StopAxis:
    case CommandKind::ClearFault:
      return true;
    default:
      return false;
  }
}

std::string describe(const Command& command) {
  switch (command.kind) {
    case CommandKind::Identify:
      return "*IDN?";
    case CommandKind::Reset:
      return "*RST";
    case CommandKind::ErrorQuery:
      return "SYST:ERR?";
    case CommandKind::StopAll:
      return "STOP";
    default:
      break;
  }
  // Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a known false positive) on
  // "literal" + std::string&& here.
  std::string text = "AX";
  text += std::to_string(axisNumber(command.axis));
  text += ':';
  text.append(keywordOf(command.kind));
  std::string parameter;
  switch (command.kind) {
    case CommandKind::Enable:
      parameter = command.on ? "ON" : "OFF";
      break;
    case CommandKind::SetPosition:
      parameter = ascii::formatFixed(command.value, kPositionDecimalsSent);
      break;
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
      parameter = ascii::formatFixed(command.value, kRateDecimals);
      break;
    case CommandKind::SetWindow:
      parameter = ascii::formatFixed(command.value, kWindowDecimals);
      break;
    case CommandKind::SetDwell:
      parameter = std::to_string(command.dwellMs);
      break;
    default:
      if (!isSetting(command.kind)) text += '?';
      break;
  }
  if (!parameter.empty()) {
    text += ' ';
    text += parameter;
  }
  return text;
}

Result<std::string> formatCommand(const Command& command) {
  if (command.axis != Axis::Outer && command.axis != Axis::Inner) {
    return fail(Errc::InvalidArgument, "turntable: axis " + std::to_string(axisNumber(command.axis)) +
                                           " does not exist (1 outer, 2 inner)");
  }
  switch (command.kind) {
    case CommandKind::SetPosition:
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
    case CommandKind::SetWindow:
      if (!std::isfinite(command.value)) {
        return fail(Errc::InvalidArgument, "turntable: AX" + std::to_string(axisNumber(command.axis)) + ":" +
                                               std::string(keywordOf(command.kind)) +
                                               " needs a finite value, got " + std::to_string(command.value));
      }
      break;
    default:
      break;
  }
  std::string line = describe(command);
  if (line.size() > ascii::kMaxLineBytes) {
    return fail(Errc::InvalidArgument, "turntable: '" + line.substr(0, 40) + "...' is longer than the " +
                                           std::to_string(ascii::kMaxLineBytes) + " bytes a line may have");
  }
  line += '\n';
  return line;
}

Result<double> parseFixedReply(std::string_view reply, int decimals, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  const auto value = ascii::readFixed(*body, decimals);
  if (!value) {
    return tl::unexpected(
        ascii::unexpectedReply(kDevice, command, "a number in %." + std::to_string(decimals) + "f", *body));
  }
  return *value;
}

Result<double> parsePositionReply(std::string_view reply, std::string_view command) {
  return parseFixedReply(reply, kPositionDecimalsReply, command);
}

Result<double> parseRateReply(std::string_view reply, std::string_view command) {
  return parseFixedReply(reply, kRateDecimals, command);
}

Result<double> parseWindowReply(std::string_view reply, std::string_view command) {
  return parseFixedReply(reply, kWindowDecimals, command);
}

Result<int> parseDwellReply(std::string_view reply, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  const auto value = ascii::readInteger(*body);
  if (!value || *value < 0 || *value > icd::kMaxDwellMs) {
    return tl::unexpected(ascii::unexpectedReply(kDevice, command, "a dwell in %d ms, 0 .. 10000", *body));
  }
  return static_cast<int>(*value);
}

Result<AxisLimits> parseLimitsReply(std::string_view reply, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  const std::size_t comma = body->find(',');
  std::optional<double> minDeg;
  std::optional<double> maxDeg;
  if (comma != std::string_view::npos) {
    minDeg = ascii::readFixed(body->substr(0, comma), kRateDecimals);
    maxDeg = ascii::readFixed(body->substr(comma + 1), kRateDecimals);
  }
  if (!minDeg || !maxDeg || *minDeg > *maxDeg) {
    return tl::unexpected(
        ascii::unexpectedReply(kDevice, command, "limits %.4f,%.4f with min <= max", *body));
  }
  return AxisLimits{*minDeg, *maxDeg};
}

Result<AxisStatus> parseStatusReply(std::string_view reply, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  const auto value = ascii::readInteger(*body);
  if (!value || *value < 0 || *value > 63) {
    return tl::unexpected(ascii::unexpectedReply(kDevice, command, "a status bit field %d, 0 .. 63", *body));
  }
  return AxisStatus::fromBits(static_cast<int>(*value));
}

Result<std::optional<Command>> parseCommandLine(std::string_view line) {
  return ascii::parseCommandLineWith<Command>(line, toCommand);
}

std::string formatPositionReply(double deg) {
  return ascii::replyLine(ascii::formatFixed(deg, kPositionDecimalsReply));
}
std::string formatRateReply(double value) {
  return ascii::replyLine(ascii::formatFixed(value, kRateDecimals));
}
std::string formatWindowReply(double deg) {
  return ascii::replyLine(ascii::formatFixed(deg, kWindowDecimals));
}
std::string formatDwellReply(int ms) {
  return ascii::replyLine(std::to_string(ms));
}
std::string formatLimitsReply(const AxisLimits& limits) {
  return ascii::replyLine(ascii::formatFixed(limits.minDeg, kRateDecimals) + "," +
                          ascii::formatFixed(limits.maxDeg, kRateDecimals));
}
std::string formatStatusReply(const AxisStatus& status) {
  return ascii::replyLine(std::to_string(status.bits()));
}
}  // namespace sb::devices::turntable_codec
