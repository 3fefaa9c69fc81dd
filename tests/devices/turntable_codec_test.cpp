// The turntable ICD (../shared/protocols/turntable.md) byte for byte, both sides, plus the shared
// ASCII line splitter and error queue. Expected strings are written from the ICD, not from the codec.

#include "devices/turntable_codec.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "analysis/random.h"
#include "devices/ascii_line.h"

namespace sb::devices {
namespace {

namespace tp = turntable_codec;
using tp::Command;
using tp::CommandKind;

// ---- line splitter ----

TEST(AsciiLineSplitter, CutsAtLfAndStripsOneCrBeforeIt) {
  ascii::LineSplitter splitter;
  const auto lines = splitter.feed("*IDN?\r\nAX1:POS?\nA\r\r\n");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], (ascii::Line{"*IDN?", false}));
  EXPECT_EQ(lines[1], (ascii::Line{"AX1:POS?", false}));
  EXPECT_EQ(lines[2], (ascii::Line{"A\r", false}));  // only the CR right before LF is ignored
  EXPECT_EQ(splitter.pendingBytes(), 0u);
}

TEST(AsciiLineSplitter, JoinsLinesSplitAtEveryByte) {
  const std::string stream = "AX1:POS 12.5\r\n\nSTOP\n";
  ascii::LineSplitter splitter;
  std::vector<ascii::Line> lines;
  for (char c : stream) splitter.feed(std::string_view(&c, 1), lines);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].text, "AX1:POS 12.5");
  EXPECT_EQ(lines[1].text, "");  // an empty line is yielded; the parser says "no reply"
  EXPECT_EQ(lines[2].text, "STOP");
}

TEST(AsciiLineSplitter, LineOfExactly256BytesIsKeptWithOrWithoutCr) {
  const std::string body(256, 'x');
  ascii::LineSplitter splitter;
  const auto lines = splitter.feed(body + "\n" + body + "\r\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_FALSE(lines[0].overLength);
  EXPECT_EQ(lines[0].text, body);
  EXPECT_FALSE(lines[1].overLength);
  EXPECT_EQ(lines[1].text, body);
}

TEST(AsciiLineSplitter, OverLengthLineIsDiscardedAndReportedOnceAtItsLf) {
  ascii::LineSplitter splitter;
  std::vector<ascii::Line> lines;
  const std::string longLine(1000, 'y');
  for (std::size_t i = 0; i < longLine.size(); i += 7) splitter.feed(longLine.substr(i, 7), lines);
  EXPECT_TRUE(lines.empty());
  EXPECT_TRUE(splitter.discarding());
  EXPECT_EQ(splitter.pendingBytes(), 0u);  // not buffered
  splitter.feed("\r\n*IDN?\n", lines);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_TRUE(lines[0].overLength);
  EXPECT_EQ(lines[0].text, "");
  EXPECT_EQ(lines[1], (ascii::Line{"*IDN?", false}));

  lines.clear();
  splitter.feed(std::string(257, 'z') + "\n", lines);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_TRUE(lines[0].overLength);
}

TEST(AsciiLineSplitter, ResetForgetsAnUnfinishedLine) {
  ascii::LineSplitter splitter;
  EXPECT_TRUE(splitter.feed("stale re").empty());
  EXPECT_EQ(splitter.pendingBytes(), 8u);
  splitter.reset();
  const auto lines = splitter.feed("ply\nOK\r\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].text, "ply");
  EXPECT_EQ(lines[1].text, "OK");
}

TEST(AsciiErrorQueue, HoldsSixteenAndMarksOverflowInTheLastSlot) {
  ascii::ErrorQueue queue;
  EXPECT_EQ(queue.pop(), 0);
  for (int i = 0; i < 20; ++i) queue.push(i % 2 == 0 ? -100 : -222);
  EXPECT_EQ(queue.size(), 16u);
  for (int i = 0; i < 15; ++i) EXPECT_EQ(queue.pop(), i % 2 == 0 ? -100 : -222) << i;
  EXPECT_EQ(queue.pop(), -350);
  EXPECT_EQ(queue.pop(), 0);
  queue.push(-108);
  EXPECT_EQ(queue.pop(), -108);
}

TEST(AsciiNumbers, ScaledParseRoundsTheDecimalTextHalfAwayFromZero) {
  EXPECT_EQ(ascii::parseScaled("2.345", 2, 100000).value(), 235);
  EXPECT_EQ(ascii::parseScaled("-2.345", 2, 100000).value(), -235);
  EXPECT_EQ(ascii::parseScaled("2.3449999", 2, 100000).value(), 234);
  EXPECT_EQ(ascii::parseScaled("2345e-3", 2, 100000).value(), 235);
  EXPECT_EQ(ascii::parseScaled("0.004", 2, 100000).value(), 0);
  EXPECT_EQ(ascii::parseScaled("0.005", 2, 100000).value(), 1);
  EXPECT_EQ(ascii::parseScaled("1e-500", 2, 100000).value(), 0);
  EXPECT_EQ(ascii::parseScaled("1e500", 2, 100000).error().deviceCode, -222);
  EXPECT_EQ(ascii::parseScaled("1..2", 2, 100000).error().deviceCode, -100);
}

TEST(AsciiNumbers, StrictReplyFormatsAreExactlyWhatPrintfProduces) {
  EXPECT_EQ(ascii::readFixed("12.345678", 6).value(), 12.345678);
  EXPECT_EQ(ascii::readFixed("-0.000000", 6).value(), 0.0);
  EXPECT_FALSE(ascii::readFixed("12.34567", 6));
  EXPECT_FALSE(ascii::readFixed("012.345678", 6));
  EXPECT_FALSE(ascii::readFixed("+1.000000", 6));
  EXPECT_FALSE(ascii::readFixed(".000000", 6));
  EXPECT_FALSE(ascii::readFixed("1e2", 6));
  EXPECT_EQ(ascii::readInteger("0").value(), 0);
  EXPECT_EQ(ascii::readInteger("-350").value(), -350);
  EXPECT_FALSE(ascii::readInteger("-0"));
  EXPECT_FALSE(ascii::readInteger("07"));
  EXPECT_FALSE(ascii::readInteger("7 "));
  EXPECT_FALSE(ascii::readInteger(""));
}

// formatFixed() writes what printf's "%.*f" writes (the ICDs' number format), minus the sign of a
// zero, for ties, ulp neighbours of ties, large and tiny values.
TEST(AsciiNumbers, FixedFormatIsPrintfsDigitForDigit) {
  const auto printf = [](double value, int decimals) {
    std::array<char, 512> buffer{};
    std::snprintf(buffer.data(), buffer.size(), "%.*f", decimals, value);
    std::string text(buffer.data());
    if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
    return text;
  };
  std::vector<double> values{0.0,        -0.0,  0.5,     1.5,        2.5,         -2.5,   0.125,    0.0000005,
                             -0.0000004, 1e300, -1e-300, 12.3456785, 179.9999995, -180.0, 1.0 / 3.0};
  analysis::Random random(20261216);
  for (int i = 0; i < 2000; ++i) {
    const double v = random.uniform(-200.0, 200.0);
    values.push_back(v);
    values.push_back(std::nextafter(std::round(v * 1e6) / 1e6 + 5e-7, 0.0));  // near a tie of 6 decimals
  }
  for (const double v : values) {
    for (const int decimals : {0, 2, 4, 6, 9})
      EXPECT_EQ(ascii::formatFixed(v, decimals), printf(v, decimals)) << v;
  }
}

// ---- host side: commands ----

std::string line(const Command& command) {
  return tp::formatCommand(command).value();
}

TEST(TurntableHostCommands, FormatEveryCommandOfTheIcd) {
  EXPECT_EQ(line(Command::identify()), "*IDN?\n");
  EXPECT_EQ(line(Command::reset()), "*RST\n");
  EXPECT_EQ(line(Command::errorQuery()), "SYST:ERR?\n");
  EXPECT_EQ(line(Command::stopAll()), "STOP\n");
  EXPECT_EQ(line(Command::enable(Axis::Outer, true)), "AX1:ENAB ON\n");
  EXPECT_EQ(line(Command::enable(Axis::Inner, false)), "AX2:ENAB OFF\n");
  EXPECT_EQ(line(Command::setPosition(Axis::Outer, 12.345678)), "AX1:POS 12.34568\n");
  EXPECT_EQ(line(Command::setPosition(Axis::Inner, -90.0)), "AX2:POS -90.00000\n");
  EXPECT_EQ(line(Command::setPosition(Axis::Outer, -0.000001)), "AX1:POS 0.00000\n");
  EXPECT_EQ(line(Command::setRate(Axis::Outer, 10.0)), "AX1:RATE 10.0000\n");
  EXPECT_EQ(line(Command::setAccel(Axis::Inner, 50.0)), "AX2:ACC 50.0000\n");
  EXPECT_EQ(line(Command::setWindow(Axis::Outer, 0.00005)), "AX1:WIN 0.000050\n");
  EXPECT_EQ(line(Command::setDwell(Axis::Inner, 200)), "AX2:DWEL 200\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryPosition, Axis::Outer)), "AX1:POS?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryTarget, Axis::Inner)), "AX2:TARG?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryRate, Axis::Outer)), "AX1:RATE?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryAccel, Axis::Outer)), "AX1:ACC?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryWindow, Axis::Outer)), "AX1:WIN?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryDwell, Axis::Outer)), "AX1:DWEL?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryLimits, Axis::Inner)), "AX2:LIM?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::QueryStatus, Axis::Inner)), "AX2:STAT?\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::StopAxis, Axis::Outer)), "AX1:STOP\n");
  EXPECT_EQ(line(Command::forAxis(CommandKind::ClearFault, Axis::Inner)), "AX2:CLR\n");
}

TEST(TurntableHostCommands, RefuseValuesThatCannotBeSent) {
  const auto nanPos = tp::formatCommand(Command::setPosition(Axis::Outer, std::nan("")));
  ASSERT_FALSE(nanPos);
  EXPECT_EQ(nanPos.error().code, Errc::InvalidArgument);
  EXPECT_NE(nanPos.error().message.find("AX1:POS"), std::string::npos);
  EXPECT_FALSE(tp::formatCommand(Command::setRate(Axis::Inner, INFINITY)));
  const auto huge = tp::formatCommand(Command::setPosition(Axis::Outer, 1e300));
  ASSERT_FALSE(huge);  // would be a line over 256 bytes
  EXPECT_EQ(huge.error().code, Errc::InvalidArgument);
}

// ---- host side: replies ----

TEST(TurntableHostReplies, OkWithOrWithoutLineEnd) {
  EXPECT_TRUE(ascii::parseOkReply(tp::kDialect, "OK", "AX1:ENAB ON"));
  EXPECT_TRUE(ascii::parseOkReply(tp::kDialect, "OK\r\n", "AX1:ENAB ON"));
  const auto bad = ascii::parseOkReply(tp::kDialect, "ok", "AX1:ENAB ON");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::Protocol);
  EXPECT_NE(bad.error().message.find("AX1:ENAB ON"), std::string::npos);
  EXPECT_NE(bad.error().message.find("'ok'"), std::string::npos);
  EXPECT_FALSE(ascii::parseOkReply(tp::kDialect, "", "STOP"));
  EXPECT_FALSE(ascii::parseOkReply(tp::kDialect, "OK ", "STOP"));
}

TEST(TurntableHostReplies, ErrRepliesCarryTheControllersCode) {
  const auto refused =
      ascii::parseOkReply(tp::kDialect, "ERR -222,\"Data out of range\"\r\n", "AX1:POS 200.00000");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::DeviceRefused);
  EXPECT_EQ(refused.error().deviceCode, -222);
  EXPECT_NE(refused.error().message.find("AX1:POS 200.00000"), std::string::npos);

  const auto fault = ascii::parseOkReply(tp::kDialect, "ERR 201,\"Axis in fault\"", "AX2:POS 1.00000");
  ASSERT_FALSE(fault);
  EXPECT_EQ(fault.error().code, Errc::DeviceFault);
  EXPECT_EQ(fault.error().deviceCode, 201);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR 203,\"Emergency stop\"", "x").error().code,
            Errc::DeviceFault);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR 202,\"Axis not enabled\"", "x").error().deviceCode, 202);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR 204,\"Not allowed while moving\"", "x").error().deviceCode,
            204);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR -100,\"Command error\"", "x").error().deviceCode, -100);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR -108,\"Parameter not allowed\"", "x").error().deviceCode,
            -108);
  // A text that is not the ICD's, an unlisted code, or a malformed ERR line is a protocol error.
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR -222,\"Data Out Of Range\"", "x").error().code,
            Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR 999,\"Strange\"", "x").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR -222", "x").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR 0,\"No error\"", "x").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(tp::kDialect, "ERR -222,Data out of range", "x").error().code,
            Errc::Protocol);
  // An ERR reply to a query is refused the same way.
  EXPECT_EQ(tp::parsePositionReply("ERR -100,\"Command error\"", "AX1:POS?").error().deviceCode, -100);
}

TEST(TurntableHostReplies, ValuesInTheirExactFormats) {
  EXPECT_DOUBLE_EQ(tp::parsePositionReply("12.345678\r\n", "AX1:POS?").value(), 12.345678);
  EXPECT_DOUBLE_EQ(tp::parsePositionReply("-179.999990", "AX1:TARG?").value(), -179.99999);
  EXPECT_DOUBLE_EQ(tp::parseRateReply("10.0000", "AX1:RATE?").value(), 10.0);
  EXPECT_DOUBLE_EQ(tp::parseRateReply("200.0000", "AX1:ACC?").value(), 200.0);
  EXPECT_DOUBLE_EQ(tp::parseWindowReply("0.000050", "AX1:WIN?").value(), 0.00005);
  EXPECT_EQ(tp::parseDwellReply("200", "AX1:DWEL?").value(), 200);
  const auto limits = tp::parseLimitsReply("-90.0000,90.0000\r\n", "AX2:LIM?").value();
  EXPECT_DOUBLE_EQ(limits.minDeg, -90.0);
  EXPECT_DOUBLE_EQ(limits.maxDeg, 90.0);
  const auto status = tp::parseStatusReply("5", "AX1:STAT?").value();
  EXPECT_EQ(status, (AxisStatus{true, false, true, false, false, false}));
  EXPECT_EQ(tp::parseStatusReply("63", "AX1:STAT?").value().bits(), 63);
}

TEST(TurntableHostReplies, AnythingElseIsAProtocolErrorNamingCommandAndText) {
  const auto wrongDecimals = tp::parsePositionReply("12.34567", "AX1:POS?");
  ASSERT_FALSE(wrongDecimals);
  EXPECT_EQ(wrongDecimals.error().code, Errc::Protocol);
  EXPECT_NE(wrongDecimals.error().message.find("AX1:POS?"), std::string::npos);
  EXPECT_NE(wrongDecimals.error().message.find("12.34567"), std::string::npos);
  for (const char* reply : {"", "OK", "nan", "+1.000000", "01.000000", " 1.000000", "1.000000 ", "1,000000",
                            "1.0000000", "inf"}) {
    EXPECT_EQ(tp::parsePositionReply(reply, "AX1:POS?").error().code, Errc::Protocol) << reply;
  }
  EXPECT_FALSE(tp::parseRateReply("10.000000", "AX1:RATE?"));  // %.6f where %.4f is due
  EXPECT_FALSE(tp::parseDwellReply("200.0", "AX1:DWEL?"));
  EXPECT_FALSE(tp::parseDwellReply("-1", "AX1:DWEL?"));
  EXPECT_FALSE(tp::parseDwellReply("10001", "AX1:DWEL?"));
  EXPECT_FALSE(tp::parseLimitsReply("-90.0000, 90.0000", "AX2:LIM?"));
  EXPECT_FALSE(tp::parseLimitsReply("90.0000,-90.0000", "AX2:LIM?"));
  EXPECT_FALSE(tp::parseLimitsReply("-90.0000,90.0000,1.0000", "AX2:LIM?"));
  EXPECT_FALSE(tp::parseLimitsReply("-90.0000", "AX2:LIM?"));
  EXPECT_FALSE(tp::parseStatusReply("64", "AX1:STAT?"));
  EXPECT_FALSE(tp::parseStatusReply("-1", "AX1:STAT?"));
  EXPECT_FALSE(tp::parseStatusReply("0x05", "AX1:STAT?"));
}

TEST(TurntableHostReplies, IdentityAndErrorQueue) {
  const auto identity =
      ascii::parseIdentityReply(tp::kDialect, "ACME Motion,TT-2000,SN0042,2.1.7\r\n").value();
  EXPECT_EQ(identity, (ascii::Identity{"ACME Motion", "TT-2000", "SN0042", "2.1.7"}));
  EXPECT_EQ(ascii::parseIdentityReply(tp::kDialect, "ACME,TT-2000,SN0042").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseIdentityReply(tp::kDialect, "OK").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseIdentityReply(tp::kDialect, "12.000000").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseIdentityReply(tp::kDialect, "A,B,,D").error().code, Errc::Protocol);

  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "0,\"No error\"\r\n").value(),
            (ascii::CodeText{0, "No error"}));
  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "-350,\"Error queue overflow\"").value().code, -350);
  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "204,\"Not allowed while moving\"").value().code, 204);
  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "-100,\"Syntax error\"").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "0,No error").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, "OK").error().code, Errc::Protocol);
}

// ---- controller side: command lines ----

Command parsed(std::string_view text) {
  auto result = tp::parseCommandLine(text);
  EXPECT_TRUE(result) << text << ": " << (result ? "" : result.error().message);
  if (!result || !*result) return Command{};
  return **result;
}

int refusal(std::string_view text) {
  auto result = tp::parseCommandLine(text);
  EXPECT_FALSE(result) << "'" << text << "' was accepted";
  if (result) return 0;
  EXPECT_EQ(result.error().code, Errc::DeviceRefused);
  EXPECT_FALSE(result.error().message.empty());
  return result.error().deviceCode;
}

TEST(TurntableControllerParse, EveryListedFormCaseInsensitive) {
  EXPECT_EQ(parsed("*IDN?"), Command::identify());
  EXPECT_EQ(parsed("*idn?"), Command::identify());
  EXPECT_EQ(parsed("*RST"), Command::reset());
  EXPECT_EQ(parsed("syst:err?"), Command::errorQuery());
  EXPECT_EQ(parsed("Stop"), Command::stopAll());
  EXPECT_EQ(parsed("AX1:ENAB ON"), Command::enable(Axis::Outer, true));
  EXPECT_EQ(parsed("ax2:enab off"), Command::enable(Axis::Inner, false));
  EXPECT_EQ(parsed("AX1:POS 12.5"), Command::setPosition(Axis::Outer, 12.5));
  EXPECT_EQ(parsed("AX2:POS -1.5e1"), Command::setPosition(Axis::Inner, -15.0));
  EXPECT_EQ(parsed("AX1:POS +3"), Command::setPosition(Axis::Outer, 3.0));
  EXPECT_EQ(parsed("AX1:POS .5"), Command::setPosition(Axis::Outer, 0.5));
  EXPECT_EQ(parsed("AX1:POS 3."), Command::setPosition(Axis::Outer, 3.0));
  EXPECT_EQ(parsed("AX1:POS 1E-400"), Command::setPosition(Axis::Outer, 0.0));  // underflow is 0
  EXPECT_EQ(parsed("ax1:pos?"), Command::forAxis(CommandKind::QueryPosition, Axis::Outer));
  EXPECT_EQ(parsed("AX2:TARG?"), Command::forAxis(CommandKind::QueryTarget, Axis::Inner));
  EXPECT_EQ(parsed("AX1:RATE 50"), Command::setRate(Axis::Outer, 50.0));
  EXPECT_EQ(parsed("AX1:RATE?"), Command::forAxis(CommandKind::QueryRate, Axis::Outer));
  EXPECT_EQ(parsed("AX1:ACC 200"), Command::setAccel(Axis::Outer, 200.0));
  EXPECT_EQ(parsed("AX1:ACC?"), Command::forAxis(CommandKind::QueryAccel, Axis::Outer));
  EXPECT_EQ(parsed("AX1:WIN 1"), Command::setWindow(Axis::Outer, 1.0));
  EXPECT_EQ(parsed("AX1:WIN?"), Command::forAxis(CommandKind::QueryWindow, Axis::Outer));
  EXPECT_EQ(parsed("AX1:DWEL 0"), Command::setDwell(Axis::Outer, 0));
  EXPECT_EQ(parsed("AX1:DWEL 10000"), Command::setDwell(Axis::Outer, 10000));
  EXPECT_EQ(parsed("AX1:DWEL 2e2"), Command::setDwell(Axis::Outer, 200));
  EXPECT_EQ(parsed("AX1:DWEL?"), Command::forAxis(CommandKind::QueryDwell, Axis::Outer));
  EXPECT_EQ(parsed("AX2:LIM?"), Command::forAxis(CommandKind::QueryLimits, Axis::Inner));
  EXPECT_EQ(parsed("AX2:STAT?"), Command::forAxis(CommandKind::QueryStatus, Axis::Inner));
  EXPECT_EQ(parsed("AX1:STOP"), Command::forAxis(CommandKind::StopAxis, Axis::Outer));
  EXPECT_EQ(parsed("AX2:CLR"), Command::forAxis(CommandKind::ClearFault, Axis::Inner));
  EXPECT_EQ(parsed("  AX1:POS\t 12.5  "), Command::setPosition(Axis::Outer, 12.5));
}

TEST(TurntableControllerParse, EmptyLineGetsNoReplyAndCrLfIsTheSplittersJob) {
  EXPECT_FALSE(tp::parseCommandLine("").value().has_value());
  ascii::LineSplitter splitter;
  const auto lines = splitter.feed("\r\nAX1:POS 12.5\r\n\n");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_FALSE(tp::parseCommandLine(lines[0].text).value().has_value());
  EXPECT_EQ(parsed(lines[1].text), Command::setPosition(Axis::Outer, 12.5));
  EXPECT_FALSE(tp::parseCommandLine(lines[2].text).value().has_value());
  // A CR that is not right before the LF is a control byte.
  EXPECT_EQ(refusal("AX1:POS 12.5\r"), -100);
  EXPECT_EQ(refusal("AX1:POS\r 12.5"), -100);
}

TEST(TurntableControllerParse, CommandErrors) {
  for (const char* text : {"*IDN?;*RST",
                           "AX1:POS 1;",
                           ";",
                           "AX3:POS?",
                           "AX0:POS?",
                           "AX:POS?",
                           "AX12:POS?",
                           "AXA:POS?",
                           "AX1:POSITION?",
                           "AX1:POS10",
                           "AX1:TARG 1",
                           "AX1:LIM",
                           "AX1:STAT",
                           "AX1:STOP?",
                           "AX1:CLR?",
                           "AX1:ENAB?",
                           "*IDN",
                           "*RST?",
                           "SYST:ERR",
                           "STOP?",
                           "SYST:ERROR?",
                           "MAG?",
                           "AX1",
                           "FOO",
                           "AX1:POS 0x10",
                           "AX1:POS 1.2.3",
                           "AX1:POS abc",
                           "AX1:POS 1e",
                           "AX1:POS -",
                           "AX1:POS 1 2",
                           "AX1:ENAB MAYBE",
                           "AX1:ENAB 1",
                           "   ",
                           "AX1:POS 1,",
                           "AX1:POS ,1",
                           "AX1:POS \x01",
                           "AX1:POS 1\xC2\xB0"}) {
    EXPECT_EQ(refusal(text), -100) << text;
  }
}

TEST(TurntableControllerParse, LinesOver256BytesAreCommandErrors) {
  // A valid command padded to exactly 256 bytes is accepted; one more byte is -100.
  std::string ok = "AX1:POS 1.";
  ok.append(256 - ok.size(), '0');
  ASSERT_EQ(ok.size(), 256u);
  EXPECT_EQ(parsed(ok), Command::setPosition(Axis::Outer, 1.0));
  EXPECT_EQ(refusal(ok + "0"), -100);
}

TEST(TurntableControllerParse, WrongParameterCountIs108) {
  for (const char* text :
       {"AX1:POS", "AX1:POS 1,2", "*IDN? 1", "*RST 1", "STOP 1", "SYST:ERR? 1", "AX1:STOP 1", "AX1:CLR 1",
        "AX1:ENAB", "AX1:ENAB ON,OFF", "AX1:POS? 3", "AX1:RATE", "AX1:DWEL 1,2", "AX2:LIM? 1,2"}) {
    EXPECT_EQ(refusal(text), -108) << text;
  }
}

TEST(TurntableControllerParse, DataOutOfRangeIs222) {
  for (const char* text :
       {"AX1:POS nan",   "AX1:POS NaN",    "AX1:POS inf",    "AX1:POS -INF",      "AX1:POS +Infinity",
        "AX1:POS 1e400", "AX1:POS -1e309", "AX1:RATE 0",     "AX1:RATE -1",       "AX1:RATE 50.0001",
        "AX1:ACC 0",     "AX1:ACC 200.5",  "AX1:WIN 0",      "AX1:WIN 1.0000001", "AX1:WIN -0.1",
        "AX1:DWEL -1",   "AX1:DWEL 10001", "AX1:DWEL 200.5", "AX1:DWEL nan",      "AX1:RATE inf"}) {
    EXPECT_EQ(refusal(text), -222) << text;
  }
}

TEST(TurntableControllerParse, EveryHostCommandRoundTrips) {
  const std::vector<Command> commands{Command::identify(),
                                      Command::reset(),
                                      Command::errorQuery(),
                                      Command::stopAll(),
                                      Command::enable(Axis::Outer, true),
                                      Command::enable(Axis::Inner, false),
                                      Command::setPosition(Axis::Outer, -123.45678),
                                      Command::setPosition(Axis::Inner, 89.99999),
                                      Command::setRate(Axis::Outer, 12.5),
                                      Command::setAccel(Axis::Inner, 150.25),
                                      Command::setWindow(Axis::Outer, 0.000123),
                                      Command::setDwell(Axis::Inner, 1234),
                                      Command::forAxis(CommandKind::QueryPosition, Axis::Outer),
                                      Command::forAxis(CommandKind::QueryTarget, Axis::Inner),
                                      Command::forAxis(CommandKind::QueryRate, Axis::Inner),
                                      Command::forAxis(CommandKind::QueryAccel, Axis::Outer),
                                      Command::forAxis(CommandKind::QueryWindow, Axis::Inner),
                                      Command::forAxis(CommandKind::QueryDwell, Axis::Outer),
                                      Command::forAxis(CommandKind::QueryLimits, Axis::Outer),
                                      Command::forAxis(CommandKind::QueryStatus, Axis::Inner),
                                      Command::forAxis(CommandKind::StopAxis, Axis::Inner),
                                      Command::forAxis(CommandKind::ClearFault, Axis::Outer)};
  for (const Command& command : commands) {
    std::string text = line(command);
    ASSERT_EQ(text.back(), '\n');
    text.pop_back();
    EXPECT_EQ(parsed(text), command) << text;
  }
}

// ---- controller side: replies ----

TEST(TurntableControllerReplies, ExactBytes) {
  EXPECT_EQ(ascii::formatOkReply(), "OK\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, -100), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, -108), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, -222), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, -350), "ERR -350,\"Error queue overflow\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, 201), "ERR 201,\"Axis in fault\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, 202), "ERR 202,\"Axis not enabled\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, 203), "ERR 203,\"Emergency stop\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(tp::kDialect, 204), "ERR 204,\"Not allowed while moving\"\r\n");
  EXPECT_EQ(ascii::formatErrorQueueReply(tp::kDialect, 0), "0,\"No error\"\r\n");
  EXPECT_EQ(ascii::formatErrorQueueReply(tp::kDialect, -222), "-222,\"Data out of range\"\r\n");
  EXPECT_EQ(ascii::formatErrorQueueReply(tp::kDialect, -350), "-350,\"Error queue overflow\"\r\n");
  EXPECT_EQ(tp::formatPositionReply(12.3456789), "12.345679\r\n");
  EXPECT_EQ(tp::formatPositionReply(-180.0), "-180.000000\r\n");
  EXPECT_EQ(tp::formatPositionReply(-0.0000001), "0.000000\r\n");
  EXPECT_EQ(tp::formatRateReply(10.0), "10.0000\r\n");
  EXPECT_EQ(tp::formatRateReply(0.00004), "0.0000\r\n");
  EXPECT_EQ(tp::formatWindowReply(0.00005), "0.000050\r\n");
  EXPECT_EQ(tp::formatDwellReply(200), "200\r\n");
  EXPECT_EQ(tp::formatLimitsReply(AxisLimits{-180.0, 180.0}), "-180.0000,180.0000\r\n");
  EXPECT_EQ(tp::formatStatusReply(AxisStatus{true, true, false, false, true, false}), "19\r\n");
  EXPECT_EQ(ascii::formatIdentityReply(ascii::Identity{"Starbench", "SimTurntable", "0001", "1.0"}),
            "Starbench,SimTurntable,0001,1.0\r\n");
}

TEST(TurntableControllerReplies, HostParsesWhatTheControllerFormats) {
  EXPECT_TRUE(ascii::parseOkReply(tp::kDialect, ascii::formatOkReply(), "STOP"));
  EXPECT_DOUBLE_EQ(tp::parsePositionReply(tp::formatPositionReply(-12.125), "AX1:POS?").value(), -12.125);
  EXPECT_DOUBLE_EQ(tp::parseRateReply(tp::formatRateReply(33.5), "AX1:RATE?").value(), 33.5);
  EXPECT_DOUBLE_EQ(tp::parseWindowReply(tp::formatWindowReply(0.0002), "AX1:WIN?").value(), 0.0002);
  EXPECT_EQ(tp::parseDwellReply(tp::formatDwellReply(750), "AX1:DWEL?").value(), 750);
  EXPECT_EQ(tp::parseStatusReply(tp::formatStatusReply(AxisStatus::fromBits(42)), "AX1:STAT?").value().bits(),
            42);
  for (int code : {-100, -108, -222, -350, 201, 202, 203, 204}) {
    EXPECT_EQ(ascii::parseOkReply(tp::kDialect, ascii::formatErrorReply(tp::kDialect, code), "x")
                  .error()
                  .deviceCode,
              code);
    EXPECT_EQ(ascii::parseErrorQueueReply(tp::kDialect, ascii::formatErrorQueueReply(tp::kDialect, code))
                  .value()
                  .code,
              code);
  }
}

}  // namespace
}  // namespace sb::devices
