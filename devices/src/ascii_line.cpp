#include "devices/ascii_line.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace sb::devices::ascii {
namespace {

bool isBlank(char c) {
  return c == ' ' || c == '\t';
}
bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

std::string_view trimBlanks(std::string_view text) {
  while (!text.empty() && isBlank(text.front())) text.remove_prefix(1);
  while (!text.empty() && isBlank(text.back())) text.remove_suffix(1);
  return text;
}

std::string fmtHex(unsigned value) {
  char text[8];
  std::snprintf(text, sizeof text, "%02X", value & 0xFFu);
  return text;
}

char upper(char c) {
  return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
}

bool equalsNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (upper(a[i]) != upper(b[i])) return false;
  }
  return true;
}

// Quotes a received parameter for a message, shortened so one message stays one line.
std::string quoted(std::string_view text) {
  std::string out = "'";
  out.append(text.substr(0, 40));
  if (text.size() > 40) out += "...";
  out += "'";
  return out;
}

// A number as written: value = (negative ? -1 : 1) * digits * 10^exponent, exactly.
struct Decimal {
  bool negative = false;
  std::string digits;  // significant digits, no leading zeros; empty means zero
  std::int64_t exponent = 0;
};

Result<Decimal> lexDecimal(std::string_view text) {
  Decimal d;
  std::size_t i = 0;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
    d.negative = text[i] == '-';
    ++i;
  }
  const std::string_view body = text.substr(i);
  if (equalsNoCase(body, "nan") || equalsNoCase(body, "inf") || equalsNoCase(body, "infinity") ||
      (body.size() > 4 && equalsNoCase(body.substr(0, 4), "nan("))) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is not a finite number",
                kDataOutOfRange);
  }
  std::string mantissa;
  std::int64_t pointShift = 0;
  std::size_t digitCount = 0;
  while (i < text.size() && isDigit(text[i])) {
    mantissa.push_back(text[i++]);
    ++digitCount;
  }
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && isDigit(text[i])) {
      mantissa.push_back(text[i++]);
      ++digitCount;
      --pointShift;
    }
  }
  if (digitCount == 0) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is not a number", kCommandError);
  }
  std::int64_t exponent = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    bool negativeExponent = false;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) {
      negativeExponent = text[i] == '-';
      ++i;
    }
    std::size_t exponentDigits = 0;
    while (i < text.size() && isDigit(text[i])) {
      // Saturate: any exponent this large already over- or underflows every format.
      if (exponent < 1'000'000'000) exponent = exponent * 10 + (text[i] - '0');
      ++i;
      ++exponentDigits;
    }
    if (exponentDigits == 0) {
      return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " has an empty exponent", kCommandError);
    }
    if (negativeExponent) exponent = -exponent;
  }
  if (i != text.size()) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is not a number", kCommandError);
  }
  std::size_t firstNonZero = 0;
  while (firstNonZero < mantissa.size() && mantissa[firstNonZero] == '0') ++firstNonZero;
  d.digits = mantissa.substr(firstNonZero);
  d.exponent = exponent + pointShift;
  // Trailing zeros carry no value: "820.0" is the whole number 82 x 10^1.
  while (!d.digits.empty() && d.digits.back() == '0') {
    d.digits.pop_back();
    ++d.exponent;
  }
  return d;
}

// Number of digits before the decimal point of |value| (may be <= 0 for values below 1).
std::int64_t magnitude(const Decimal& d) {
  return static_cast<std::int64_t>(d.digits.size()) + d.exponent;
}

Result<std::int64_t> scaledMagnitude(const Decimal& d, int decimals, std::string_view text, bool exactOnly) {
  const auto outOfRange = [&] {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is out of range", kDataOutOfRange);
  };
  if (d.digits.empty()) return std::int64_t{0};
  const std::int64_t shift = d.exponent + decimals;
  const auto digitsSize = static_cast<std::int64_t>(d.digits.size());
  if (shift >= 0) {
    if (digitsSize + shift > 18) return outOfRange();
    std::int64_t value = 0;
    for (char c : d.digits) value = value * 10 + (c - '0');
    for (std::int64_t k = 0; k < shift; ++k) value *= 10;
    return value;
  }
  const std::int64_t keep = digitsSize + shift;  // digits left of the rounding point
  if (exactOnly) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is not a whole number", kDataOutOfRange);
  }
  if (keep < 0) return std::int64_t{0};
  if (keep > 18) return outOfRange();
  std::int64_t value = 0;
  for (std::int64_t k = 0; k < keep; ++k) value = value * 10 + (d.digits[k] - '0');
  // Half away from zero on the magnitude: the first dropped digit decides.
  if (d.digits[keep] >= '5') ++value;
  return value;
}

bool isCanonicalInteger(std::string_view digits) {
  if (digits.empty() || digits.size() > 18) return false;
  for (char c : digits) {
    if (!isDigit(c)) return false;
  }
  return digits.size() == 1 || digits.front() != '0';
}

}  // namespace

void LineSplitter::feed(std::string_view bytes, std::vector<Line>& out) {
  for (char c : bytes) {
    if (discarding_) {
      if (c == '\n') {
        out.push_back(Line{std::string(), true});
        discarding_ = false;
      }
      continue;
    }
    if (c == '\n') {
      if (!pending_.empty() && pending_.back() == '\r') pending_.pop_back();
      if (pending_.size() > maxLineBytes_) {
        out.push_back(Line{std::string(), true});
      } else {
        out.push_back(Line{pending_, false});
      }
      pending_.clear();
      continue;
    }
    // One byte beyond the limit may still be the CR that is stripped; two can't be.
    if (pending_.size() > maxLineBytes_) {
      pending_.clear();
      discarding_ = true;
      continue;
    }
    pending_.push_back(c);
  }
}

Result<std::optional<CommandLine>> lexCommandLine(std::string_view line) {
  if (line.size() > kMaxLineBytes) {
    return fail(
        Errc::DeviceRefused,
        "line of " + std::to_string(line.size()) + " bytes is longer than " + std::to_string(kMaxLineBytes),
        kCommandError);
  }
  if (line.empty()) return std::optional<CommandLine>{};
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c == ';') {
      return fail(Errc::DeviceRefused,
                  "';' at column " + std::to_string(i + 1) + ": compound commands do not exist",
                  kCommandError);
    }
    if ((c < 0x20 && c != '\t') || c >= 0x7F) {
      return fail(Errc::DeviceRefused,
                  "byte 0x" + fmtHex(c) + " at column " + std::to_string(i + 1) + " is not printable ASCII",
                  kCommandError);
    }
  }
  const std::string_view trimmed = trimBlanks(line);
  if (trimmed.empty()) return fail(Errc::DeviceRefused, "a line of blanks is not a command", kCommandError);
  std::size_t headerEnd = 0;
  while (headerEnd < trimmed.size() && !isBlank(trimmed[headerEnd])) ++headerEnd;
  CommandLine command;
  std::string_view header = trimmed.substr(0, headerEnd);
  if (header.back() == '?') {
    command.query = true;
    header.remove_suffix(1);
  }
  command.header.reserve(header.size());
  for (char c : header) command.header.push_back(upper(c));
  std::string_view rest = trimBlanks(trimmed.substr(headerEnd));
  if (!rest.empty()) {
    while (true) {
      const std::size_t comma = rest.find(',');
      const std::string_view param = trimBlanks(rest.substr(0, comma));
      if (param.empty()) {
        return fail(Errc::DeviceRefused, "empty parameter in " + quoted(trimmed), kCommandError);
      }
      command.params.emplace_back(param);
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
  }
  return std::optional<CommandLine>{std::move(command)};
}

Status expectParamCount(const CommandLine& line, std::size_t count) {
  if (line.params.size() == count) return {};
  return fail(Errc::DeviceRefused,
              line.name() + " takes " + std::to_string(count) + " parameter(s), got " +
                  std::to_string(line.params.size()),
              kParameterNotAllowed);
}

Error unknownCommand(const CommandLine& line) {
  std::string message = "unknown command '";
  message += line.name();
  message += '\'';
  return Error{Errc::DeviceRefused, std::move(message), kCommandError};
}

Result<bool> parseOnOff(const CommandLine& line, const std::string& param) {
  if (equalsNoCase(param, "ON")) return true;
  if (equalsNoCase(param, "OFF")) return false;
  std::string message = line.name();
  message += " takes ON or OFF, got '";
  message += param;
  message += '\'';
  return fail(Errc::DeviceRefused, std::move(message), kCommandError);
}

Result<double> parseNumber(std::string_view text) {
  auto decimal = lexDecimal(text);
  if (!decimal) return tl::unexpected(decimal.error());
  const Decimal& d = *decimal;
  if (d.digits.empty()) return d.negative ? -0.0 : 0.0;
  const std::int64_t mag = magnitude(d);
  if (mag > 330) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " overflows a double", kDataOutOfRange);
  }
  if (mag < -400) return d.negative ? -0.0 : 0.0;
  // from_chars is locale-independent; it takes no leading '+'.
  std::string_view body = text;
  if (!body.empty() && body.front() == '+') body.remove_prefix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(body.data(), body.data() + body.size(), value);
  if (ec == std::errc::result_out_of_range) {
    if (mag > 0) {
      return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " overflows a double", kDataOutOfRange);
    }
    return d.negative ? -0.0 : 0.0;
  }
  if (ec != std::errc() || ptr != body.data() + body.size() || !std::isfinite(value)) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is not a number", kCommandError);
  }
  return value;
}

Result<std::int64_t> parseScaled(std::string_view text, int decimals, std::int64_t maxAbs) {
  auto decimal = lexDecimal(text);
  if (!decimal) return tl::unexpected(decimal.error());
  auto value = scaledMagnitude(*decimal, decimals, text, false);
  if (!value) return value;
  if (*value > maxAbs) {
    return fail(Errc::DeviceRefused, "parameter " + quoted(text) + " is out of range", kDataOutOfRange);
  }
  return decimal->negative ? -*value : *value;
}

Result<std::int64_t> parseWholeNumber(std::string_view text, std::int64_t minValue, std::int64_t maxValue) {
  auto decimal = lexDecimal(text);
  if (!decimal) return tl::unexpected(decimal.error());
  auto value = scaledMagnitude(*decimal, 0, text, true);
  if (!value) return value;
  const std::int64_t signedValue = decimal->negative ? -*value : *value;
  if (signedValue < minValue || signedValue > maxValue) {
    return fail(Errc::DeviceRefused,
                "parameter " + quoted(text) + " is outside " + std::to_string(minValue) + " .. " +
                    std::to_string(maxValue),
                kDataOutOfRange);
  }
  return signedValue;
}

std::string formatFixed(double value, int decimals) {
  // std::to_chars is printf's "%.*f" to the digit (exact decimal expansion, correctly rounded)
  // without its locale and format parsing: every command and reply formats numbers.
  std::array<char, 512> buffer{};  // DBL_MAX in fixed notation is 309 digits, before the decimals
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                          std::chars_format::fixed, std::clamp(decimals, 0, 100));
  if (error != std::errc()) return std::string();
  std::string text(buffer.data(), end);
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

std::optional<double> readFixed(std::string_view text, int decimals) {
  std::string_view body = text;
  if (!body.empty() && body.front() == '-') body.remove_prefix(1);
  std::string_view intPart = body;
  if (decimals > 0) {
    const std::size_t point = body.find('.');
    if (point == std::string_view::npos) return std::nullopt;
    intPart = body.substr(0, point);
    const std::string_view fraction = body.substr(point + 1);
    if (fraction.size() != static_cast<std::size_t>(decimals)) return std::nullopt;
    for (char c : fraction) {
      if (!isDigit(c)) return std::nullopt;
    }
  }
  if (!isCanonicalInteger(intPart)) return std::nullopt;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> readInteger(std::string_view text) {
  std::string_view body = text;
  const bool negative = !body.empty() && body.front() == '-';
  if (negative) body.remove_prefix(1);
  if (!isCanonicalInteger(body)) return std::nullopt;
  if (negative && body == "0") return std::nullopt;
  std::int64_t value = 0;
  for (char c : body) value = value * 10 + (c - '0');
  return negative ? -value : value;
}

std::optional<Identity> readIdentity(std::string_view text) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    fields.emplace_back(
        text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (fields.size() != 4) return std::nullopt;
  for (const std::string& field : fields) {
    if (field.empty()) return std::nullopt;
    for (char c : field) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u >= 0x7F || c == '"') return std::nullopt;
    }
  }
  return Identity{fields[0], fields[1], fields[2], fields[3]};
}

std::string formatIdentity(const Identity& identity) {
  return identity.vendor + "," + identity.model + "," + identity.serial + "," + identity.firmware;
}

std::optional<CodeText> readCodeText(std::string_view text) {
  const std::size_t comma = text.find(',');
  if (comma == std::string_view::npos) return std::nullopt;
  const auto code = readInteger(text.substr(0, comma));
  if (!code || *code < -1'000'000 || *code > 1'000'000) return std::nullopt;
  const std::string_view quotedText = text.substr(comma + 1);
  if (quotedText.size() < 2 || quotedText.front() != '"' || quotedText.back() != '"') return std::nullopt;
  const std::string_view inner = quotedText.substr(1, quotedText.size() - 2);
  for (char c : inner) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7F || c == '"') return std::nullopt;
  }
  return CodeText{static_cast<int>(*code), std::string(inner)};
}

std::string formatCodeText(int code, std::string_view text) {
  std::string out = std::to_string(code);
  out += ",\"";
  out.append(text);
  out += '"';
  return out;
}

std::optional<std::string_view> errorText(const Dialect& dialect, int code) {
  switch (code) {
    case kNoError:
      return "No error";
    case kCommandError:
      return "Command error";
    case kParameterNotAllowed:
      return "Parameter not allowed";
    case kDataOutOfRange:
      return "Data out of range";
    case kQueueOverflow:
      return "Error queue overflow";
    default:
      break;
  }
  for (const DeviceError& entry : dialect.ownErrors) {
    if (entry.code == code) return entry.text;
  }
  return std::nullopt;
}

std::string describeCode(const Dialect& dialect, int code) {
  std::string text = "code ";
  text += std::to_string(code);
  text += " \"";
  text.append(errorText(dialect, code).value_or("?"));
  text += '"';
  return text;
}

Error deviceErrorFromReply(const Dialect& dialect, std::string_view command, std::string_view reply) {
  if (reply.substr(0, 4) == "ERR ") {
    const auto codeText = readCodeText(reply.substr(4));
    if (codeText && codeText->code != kNoError) {
      const auto text = errorText(dialect, codeText->code);
      if (text && *text == codeText->text) {
        bool fault = false;
        for (const DeviceError& entry : dialect.ownErrors) {
          fault = fault || (entry.fault && entry.code == codeText->code);
        }
        std::string message(dialect.device);
        message += ": '";
        message.append(command);
        message += "' refused: ";
        message.append(reply);
        return Error{fault ? Errc::DeviceFault : Errc::DeviceRefused, std::move(message), codeText->code};
      }
    }
  }
  return unexpectedReply(dialect.device, command, "ERR <code>,\"<text>\" with a code and text of the ICD",
                         reply);
}

Result<std::string_view> replyBody(const Dialect& dialect, std::string_view reply, std::string_view command) {
  const std::string_view body = stripLineEnd(reply);
  if (body.substr(0, 3) == "ERR") return tl::unexpected(deviceErrorFromReply(dialect, command, body));
  return body;
}

Status parseOkReply(const Dialect& dialect, std::string_view reply, std::string_view command) {
  auto body = replyBody(dialect, reply, command);
  if (!body) return tl::unexpected(body.error());
  if (*body != "OK") return tl::unexpected(unexpectedReply(dialect.device, command, "OK", *body));
  return {};
}

Result<Identity> parseIdentityReply(const Dialect& dialect, std::string_view reply) {
  auto body = replyBody(dialect, reply, "*IDN?");
  if (!body) return tl::unexpected(body.error());
  auto identity = readIdentity(*body);
  if (!identity) {
    return tl::unexpected(
        unexpectedReply(dialect.device, "*IDN?", "<vendor>,<model>,<serial>,<firmware>", *body));
  }
  return *identity;
}

Result<CodeText> parseErrorQueueReply(const Dialect& dialect, std::string_view reply) {
  auto body = replyBody(dialect, reply, "SYST:ERR?");
  if (!body) return tl::unexpected(body.error());
  auto codeText = readCodeText(*body);
  if (codeText) {
    const auto text = errorText(dialect, codeText->code);
    if (text && *text == codeText->text) return std::move(*codeText);
  }
  return tl::unexpected(unexpectedReply(dialect.device, "SYST:ERR?",
                                        "<code>,\"<text>\" with a code and text of the ICD", *body));
}

std::string replyLine(std::string text) {
  text += "\r\n";
  return text;
}

std::string formatOkReply() {
  return "OK\r\n";
}

std::string formatErrorReply(const Dialect& dialect, int code) {
  const auto text = errorText(dialect, code);
  // An unlisted code is a simulator bug; answer it as the generic command error rather than
  // inventing a text the host would reject.
  if (!text || code == kNoError) return formatErrorReply(dialect, kCommandError);
  std::string line = "ERR ";
  line += formatCodeText(code, *text);
  return replyLine(std::move(line));
}

std::string formatErrorQueueReply(const Dialect& dialect, int code) {
  const auto text = errorText(dialect, code);
  if (!text) return formatErrorQueueReply(dialect, kCommandError);
  return replyLine(formatCodeText(code, *text));
}

std::string formatIdentityReply(const Identity& identity) {
  return replyLine(formatIdentity(identity));
}

Error unexpectedReply(std::string_view device, std::string_view command, std::string_view expected,
                      std::string_view reply) {
  std::string message(device);
  message += ": reply to '";
  message.append(command);
  message += "' is not ";
  message.append(expected);
  message += ": ";
  message += quoted(reply);
  return Error{Errc::Protocol, std::move(message), 0};
}

std::string_view stripLineEnd(std::string_view text) {
  if (!text.empty() && text.back() == '\n') text.remove_suffix(1);
  if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
  return text;
}

void ErrorQueue::push(int code) {
  if (code == kNoError) return;
  if (codes_.size() < kDepth) {
    codes_.push_back(code);
  } else {
    codes_.back() = kQueueOverflow;
  }
}

int ErrorQueue::pop() {
  if (codes_.empty()) return kNoError;
  const int code = codes_.front();
  codes_.pop_front();
  return code;
}

}  // namespace sb::devices::ascii
