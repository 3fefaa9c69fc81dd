#include "devices/turntable_protocol.h"

#include <array>
#include <cmath>
#include <cstdint>

namespace sb::devices::turntable_protocol {
namespace {

constexpr std::string_view kDevice = "turntable";
constexpr std::array<int, 2> kFaultCodes{kAxisInFault, kEmergencyStop};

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

// A value in (0, maxValue]; the ICD's static ranges for RATE, ACC and WIN.
Result<double> positiveUpTo(const std::string& text, double maxValue, std::string_view what) {
  auto value = ascii::parseNumber(text);
  if (!value) return value;
  if (!(*value > 0.0 && *value <= maxValue)) {
    return refuse(ascii::kDataOutOfRange, std::string(what) + " " + text +
                                              " is outside 0 < value <= " + ascii::formatFixed(maxValue, 0));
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
    if (!kind) {
      return refuse(ascii::kCommandError, "unknown command '" + header + (line.query ? "?" : "") + "'");
    }
    command.kind = *kind;
  } else {
    return refuse(ascii::kCommandError, "unknown command '" + header + (line.query ? "?" : "") + "'");
  }

  const std::string name = header + (line.query ? "?" : "");
  if (line.params.size() != paramCount(command.kind)) {
    return refuse(ascii::kParameterNotAllowed, name + " takes " + std::to_string(paramCount(command.kind)) +
                                                   " parameter(s), got " +
                                                   std::to_string(line.params.size()));
  }
  switch (command.kind) {
    case CommandKind::Enable: {
      const std::string& p = line.params[0];
      std::string upperP;
      for (char c : p) upperP.push_back((c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c);
      if (upperP == "ON") {
        command.on = true;
      } else if (upperP == "OFF") {
        command.on = false;
      } else {
        return refuse(ascii::kCommandError, name + " takes ON or OFF, got '" + p + "'");
      }
      break;
    }
    case CommandKind::SetPosition: {
      auto value = ascii::parseNumber(line.params[0]);
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetRate: {
      auto value = positiveUpTo(line.params[0], kMaxRateDegPerS, name + " rate");
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetAccel: {
      auto value = positiveUpTo(line.params[0], kMaxAccelDegPerS2, name + " acceleration");
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetWindow: {
      auto value = positiveUpTo(line.params[0], kMaxWindowDeg, name + " window");
      if (!value) return tl::unexpected(value.error());
      command.value = *value;
      break;
    }
    case CommandKind::SetDwell: {
      auto value = ascii::parseWholeNumber(line.params[0], 0, kMaxDwellMs);
      if (!value) return tl::unexpected(value.error());
      command.dwellMs = static_cast<int>(*value);
      break;
    }
    default:
      break;
  }
  return std::optional<Command>{command};
}

std::string withCrLf(std::string text) {
  text += "\r\n";
  return text;
}

// The reply without its line end, or the device error it carries.
Result<std::string_view> replyBody(std::string_view reply, std::string_view command) {
  const std::string_view body = ascii::stripLineEnd(reply);
  if (body.substr(0, 3) == "ERR") {
    return tl::unexpected(ascii::deviceErrorFromReply(kDevice, command, body, &errorText, kFaultCodes));
  }
  return body;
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
    case kAxisInFault:
      return "Axis in fault";
    case kAxisNotEnabled:
      return "Axis not enabled";
    case kEmergencyStop:
      return "Emergency stop";
    case kNotAllowedWhileMoving:
      return "Not allowed while moving";
    default:
      return std::nullopt;
  }
}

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
  std::string text = "AX" + std::to_string(axisNumber(command.axis)) + ":";
  text.append(keywordOf(command.kind));
  switch (command.kind) {
    case CommandKind::Enable:
      text += command.on ? " ON" : " OFF";
      break;
    case CommandKind::SetPosition:
      text += " " + ascii::formatFixed(command.value, kPositionDecimalsSent);
      break;
    case CommandKind::SetRate:
    case CommandKind::SetAccel:
      text += " " + ascii::formatFixed(command.value, kRateDecimals);
      break;
    case CommandKind::SetWindow:
      text += " " + ascii::formatFixed(command.value, kWindowDecimals);
      break;
    case CommandKind::SetDwell:
      text += " " + std::to_string(command.dwellMs);
      break;
    default:
      if (!isSetting(command.kind)) text += "?";
      break;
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

Status parseOkReply(std::string_view reply, std::string_view command) {
  auto body = replyBody(reply, command);
  if (!body) return tl::unexpected(body.error());
  if (*body != "OK") return tl::unexpected(ascii::unexpectedReply(kDevice, command, "OK", *body));
  return {};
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
  if (!value || *value < 0 || *value > kMaxDwellMs) {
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
  // An unlisted code is a simulator bug; answer it as the generic command error rather than
  // inventing a text the host would reject.
  if (!text || code == ascii::kNoError) return formatErrorReply(ascii::kCommandError);
  return withCrLf("ERR " + ascii::formatCodeText(code, *text));
}

std::string formatErrorQueueReply(int code) {
  const auto text = errorText(code);
  if (!text) return formatErrorQueueReply(ascii::kCommandError);
  return withCrLf(ascii::formatCodeText(code, *text));
}

std::string formatPositionReply(double deg) {
  return withCrLf(ascii::formatFixed(deg, kPositionDecimalsReply));
}
std::string formatRateReply(double value) {
  return withCrLf(ascii::formatFixed(value, kRateDecimals));
}
std::string formatWindowReply(double deg) {
  return withCrLf(ascii::formatFixed(deg, kWindowDecimals));
}
std::string formatDwellReply(int ms) {
  return withCrLf(std::to_string(ms));
}
std::string formatLimitsReply(const AxisLimits& limits) {
  return withCrLf(ascii::formatFixed(limits.minDeg, kRateDecimals) + "," +
                  ascii::formatFixed(limits.maxDeg, kRateDecimals));
}
std::string formatStatusReply(const AxisStatus& status) {
  return withCrLf(std::to_string(status.bits()));
}
std::string formatIdentityReply(const ascii::Identity& identity) {
  return withCrLf(ascii::formatIdentity(identity));
}

}  // namespace sb::devices::turntable_protocol
