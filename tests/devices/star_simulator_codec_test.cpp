// The star simulator ICD (../shared/protocols/star-simulator.md) byte for byte, both sides.
// Expected strings are written from the ICD, not from the codec.

#include "devices/star_simulator_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace sb::devices {
namespace {

namespace ssp = star_simulator_codec;
using ssp::Command;
using ssp::CommandKind;

TEST(StarSimulatorHostCommands, FormatEveryCommandOfTheIcd) {
  EXPECT_EQ(ssp::formatCommand(Command::identify()), "*IDN?\n");
  EXPECT_EQ(ssp::formatCommand(Command::reset()), "*RST\n");
  EXPECT_EQ(ssp::formatCommand(Command::errorQuery()), "SYST:ERR?\n");
  EXPECT_EQ(ssp::formatCommand(Command::setMagnitudeCenti(400)), "MAG 4.00\n");
  EXPECT_EQ(ssp::formatCommand(Command::setMagnitudeCenti(-100)), "MAG -1.00\n");
  EXPECT_EQ(ssp::formatCommand(Command::setMagnitudeCenti(-5)), "MAG -0.05\n");
  EXPECT_EQ(ssp::formatCommand(Command::query(CommandKind::QueryMagnitude)), "MAG?\n");
  EXPECT_EQ(ssp::formatCommand(Command::setBand(SpectralBand{560, 820})), "BAND 560,820\n");
  EXPECT_EQ(ssp::formatCommand(Command::query(CommandKind::QueryBand)), "BAND?\n");
  EXPECT_EQ(ssp::formatCommand(Command::setLamp(true)), "LAMP ON\n");
  EXPECT_EQ(ssp::formatCommand(Command::setLamp(false)), "LAMP OFF\n");
  EXPECT_EQ(ssp::formatCommand(Command::query(CommandKind::QueryLamp)), "LAMP?\n");
  EXPECT_EQ(ssp::formatCommand(Command::query(CommandKind::QueryStatus)), "STAT?\n");
}

TEST(StarSimulatorHostCommands, MagnitudeIsRoundedHalfAwayFromZeroAsTyped) {
  EXPECT_EQ(ssp::formatSetMagnitude(2.345).value(), "MAG 2.35\n");  // 2.345 is 2.34499.. in binary
  EXPECT_EQ(ssp::formatSetMagnitude(-2.345).value(), "MAG -2.35\n");
  EXPECT_EQ(ssp::formatSetMagnitude(6.5).value(), "MAG 6.50\n");
  EXPECT_EQ(ssp::formatSetMagnitude(1.004).value(), "MAG 1.00\n");
  EXPECT_EQ(ssp::formatSetMagnitude(-0.004).value(), "MAG 0.00\n");
  EXPECT_EQ(ssp::formatSetMagnitude(0.005).value(), "MAG 0.01\n");
  EXPECT_EQ(ssp::magnitudeToCenti(7.995).value(), 800);
  const auto bad = ssp::formatSetMagnitude(std::nan(""));
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, Errc::InvalidArgument);
  EXPECT_FALSE(ssp::formatSetMagnitude(INFINITY));
}

TEST(StarSimulatorHostReplies, OkAndErr) {
  EXPECT_TRUE(ascii::parseOkReply(ssp::kDialect, "OK\r\n", "LAMP ON"));
  const auto lamp = ascii::parseOkReply(ssp::kDialect, "ERR 301,\"Lamp failure\"\r\n", "LAMP ON");
  ASSERT_FALSE(lamp);
  EXPECT_EQ(lamp.error().code, Errc::DeviceFault);
  EXPECT_EQ(lamp.error().deviceCode, 301);
  EXPECT_NE(lamp.error().message.find("LAMP ON"), std::string::npos);
  EXPECT_EQ(ascii::parseOkReply(ssp::kDialect, "ERR 302,\"Over temperature\"", "LAMP ON").error().deviceCode,
            302);
  const auto range = ascii::parseOkReply(ssp::kDialect, "ERR -222,\"Data out of range\"", "MAG 9.00");
  EXPECT_EQ(range.error().code, Errc::DeviceRefused);
  EXPECT_EQ(range.error().deviceCode, -222);
  // Turntable codes are not star simulator codes.
  EXPECT_EQ(ascii::parseOkReply(ssp::kDialect, "ERR 201,\"Axis in fault\"", "x").error().code,
            Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(ssp::kDialect, "ERR 301,\"lamp failure\"", "x").error().code, Errc::Protocol);
  EXPECT_EQ(ascii::parseOkReply(ssp::kDialect, "OKAY", "x").error().code, Errc::Protocol);
}

TEST(StarSimulatorHostReplies, ValuesInTheirExactFormats) {
  EXPECT_DOUBLE_EQ(ssp::parseMagnitudeReply("4.00\r\n").value(), 4.0);
  EXPECT_DOUBLE_EQ(ssp::parseMagnitudeReply("-1.00").value(), -1.0);
  EXPECT_DOUBLE_EQ(ssp::parseMagnitudeReply("8.00").value(), 8.0);
  for (const char* reply : {"4.0", "4.000", "8.01", "-1.01", "+4.00", "04.00", "", "ERR", "four"}) {
    EXPECT_EQ(ssp::parseMagnitudeReply(reply).error().code, Errc::Protocol) << reply;
  }
  EXPECT_EQ(ssp::parseBandReply("560,820").value(), (SpectralBand{560, 820}));
  EXPECT_EQ(ssp::parseBandReply("400,1000\r\n").value(), (SpectralBand{400, 1000}));
  for (const char* reply : {"560, 820", "560", "820,560", "560,560", "399,820", "560,1001", "560.0,820"}) {
    EXPECT_EQ(ssp::parseBandReply(reply).error().code, Errc::Protocol) << reply;
  }
  EXPECT_TRUE(ssp::parseLampReply("ON\r\n").value());
  EXPECT_FALSE(ssp::parseLampReply("OFF").value());
  EXPECT_FALSE(ssp::parseLampReply("on"));
  EXPECT_FALSE(ssp::parseLampReply("1"));
  EXPECT_EQ(ssp::parseStatusReply("3").value(), (StarSimulatorStatus{true, true, false, false}));
  EXPECT_EQ(ssp::parseStatusReply("12").value(), (StarSimulatorStatus{false, false, true, true}));
  EXPECT_FALSE(ssp::parseStatusReply("16"));
  EXPECT_FALSE(ssp::parseStatusReply("-1"));
  EXPECT_EQ(ascii::parseIdentityReply(ssp::kDialect, "Optilab,SS-1,77,3.2").value().model, "SS-1");
  EXPECT_FALSE(ascii::parseIdentityReply(ssp::kDialect, "Optilab SS-1"));
  EXPECT_EQ(ascii::parseErrorQueueReply(ssp::kDialect, "0,\"No error\"").value().code, 0);
  EXPECT_EQ(ascii::parseErrorQueueReply(ssp::kDialect, "302,\"Over temperature\"").value().code, 302);
  EXPECT_FALSE(ascii::parseErrorQueueReply(ssp::kDialect, "204,\"Not allowed while moving\""));
}

Command parsed(std::string_view text) {
  auto result = ssp::parseCommandLine(text);
  EXPECT_TRUE(result) << text << ": " << (result ? "" : result.error().message);
  if (!result || !*result) return Command{};
  return **result;
}

int refusal(std::string_view text) {
  auto result = ssp::parseCommandLine(text);
  EXPECT_FALSE(result) << "'" << text << "' was accepted";
  if (result) return 0;
  EXPECT_EQ(result.error().code, Errc::DeviceRefused);
  return result.error().deviceCode;
}

TEST(StarSimulatorDeviceParse, EveryListedForm) {
  EXPECT_EQ(parsed("*IDN?"), Command::identify());
  EXPECT_EQ(parsed("*rst"), Command::reset());
  EXPECT_EQ(parsed("Syst:Err?"), Command::errorQuery());
  EXPECT_EQ(parsed("MAG 4"), Command::setMagnitudeCenti(400));
  EXPECT_EQ(parsed("mag -1"), Command::setMagnitudeCenti(-100));
  EXPECT_EQ(parsed("MAG 8.00"), Command::setMagnitudeCenti(800));
  EXPECT_EQ(parsed("MAG 2.345"), Command::setMagnitudeCenti(235));  // decimal half away from zero
  EXPECT_EQ(parsed("MAG -0.345"), Command::setMagnitudeCenti(-35));
  EXPECT_EQ(parsed("MAG 2.3449"), Command::setMagnitudeCenti(234));
  EXPECT_EQ(parsed("MAG 8.004"), Command::setMagnitudeCenti(800));  // rounded first, then in range
  EXPECT_EQ(parsed("MAG -1.004"), Command::setMagnitudeCenti(-100));
  EXPECT_EQ(parsed("MAG 45e-1"), Command::setMagnitudeCenti(450));
  EXPECT_EQ(parsed("MAG?"), Command::query(CommandKind::QueryMagnitude));
  EXPECT_EQ(parsed("BAND 560,820"), Command::setBand(SpectralBand{560, 820}));
  EXPECT_EQ(parsed("band 400 , 1000"), Command::setBand(SpectralBand{400, 1000}));
  EXPECT_EQ(parsed("BAND 5.6e2,820.0"), Command::setBand(SpectralBand{560, 820}));
  EXPECT_EQ(parsed("BAND?"), Command::query(CommandKind::QueryBand));
  EXPECT_EQ(parsed("LAMP ON"), Command::setLamp(true));
  EXPECT_EQ(parsed("lamp off"), Command::setLamp(false));
  EXPECT_EQ(parsed("LAMP?"), Command::query(CommandKind::QueryLamp));
  EXPECT_EQ(parsed("STAT?"), Command::query(CommandKind::QueryStatus));
  EXPECT_FALSE(ssp::parseCommandLine("").value().has_value());
}

TEST(StarSimulatorDeviceParse, Refusals) {
  for (const char* text :
       {"MAG 4;LAMP ON", "FOO", "MAGNITUDE 4", "MAG4", "STAT", "LAMP MAYBE", "LAMP 1", "*IDN", "SYST:ERR",
        "AX1:POS?", "MAG four", "MAG 4..0", "BAND 560,", "BAND ,820", "MAG", "   "}) {
    const int expected = std::string_view(text) == "MAG" ? -108 : -100;
    EXPECT_EQ(refusal(text), expected) << text;
  }
  EXPECT_EQ(refusal(std::string(257, 'M')), -100);
  for (const char* text : {"MAG 1,2", "MAG? 1", "BAND 560", "BAND 500,600,700", "LAMP", "LAMP ON,OFF",
                           "STAT? 1", "*RST 1", "BAND? 1"}) {
    EXPECT_EQ(refusal(text), -108) << text;
  }
  for (const char* text :
       {"MAG nan", "MAG inf", "MAG -Inf", "MAG 8.005", "MAG -1.005", "MAG 1e400", "MAG 100", "BAND 399,820",
        "BAND 560,1001", "BAND 820,560", "BAND 600,600", "BAND 560.5,820", "BAND nan,820", "BAND 560,inf"}) {
    EXPECT_EQ(refusal(text), -222) << text;
  }
}

TEST(StarSimulatorDeviceReplies, ExactBytes) {
  EXPECT_EQ(ascii::formatOkReply(), "OK\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, -100), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, -108), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, -222), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, -350), "ERR -350,\"Error queue overflow\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, 301), "ERR 301,\"Lamp failure\"\r\n");
  EXPECT_EQ(ascii::formatErrorReply(ssp::kDialect, 302), "ERR 302,\"Over temperature\"\r\n");
  EXPECT_EQ(ascii::formatErrorQueueReply(ssp::kDialect, 0), "0,\"No error\"\r\n");
  EXPECT_EQ(ascii::formatErrorQueueReply(ssp::kDialect, 301), "301,\"Lamp failure\"\r\n");
  EXPECT_EQ(ssp::formatMagnitudeReply(400), "4.00\r\n");
  EXPECT_EQ(ssp::formatMagnitudeReply(-5), "-0.05\r\n");
  EXPECT_EQ(ssp::formatMagnitudeReply(-100), "-1.00\r\n");
  EXPECT_EQ(ssp::formatMagnitudeReply(2.345), "2.35\r\n");
  EXPECT_EQ(ssp::formatMagnitudeReply(-0.001), "0.00\r\n");
  EXPECT_EQ(ssp::formatBandReply(SpectralBand{560, 820}), "560,820\r\n");
  EXPECT_EQ(ssp::formatLampReply(true), "ON\r\n");
  EXPECT_EQ(ssp::formatLampReply(false), "OFF\r\n");
  EXPECT_EQ(ssp::formatStatusReply(StarSimulatorStatus{true, true, false, false}), "3\r\n");
  EXPECT_EQ(ascii::formatIdentityReply(ascii::Identity{"Starbench", "SimStar", "0001", "1.0"}),
            "Starbench,SimStar,0001,1.0\r\n");
}

TEST(StarSimulatorRoundTrip, HostCommandsParseBackAndRepliesParseBack) {
  const std::vector<Command> commands{Command::identify(),
                                      Command::reset(),
                                      Command::errorQuery(),
                                      Command::setMagnitudeCenti(-100),
                                      Command::setMagnitudeCenti(799),
                                      Command::query(CommandKind::QueryMagnitude),
                                      Command::setBand(SpectralBand{400, 1000}),
                                      Command::query(CommandKind::QueryBand),
                                      Command::setLamp(true),
                                      Command::setLamp(false),
                                      Command::query(CommandKind::QueryLamp),
                                      Command::query(CommandKind::QueryStatus)};
  for (const Command& command : commands) {
    std::string text = ssp::formatCommand(command);
    text.pop_back();
    EXPECT_EQ(parsed(text), command) << text;
  }
  for (int centi = -100; centi <= 800; ++centi) {
    ASSERT_DOUBLE_EQ(ssp::parseMagnitudeReply(ssp::formatMagnitudeReply(centi)).value(), centi / 100.0);
  }
  EXPECT_EQ(ssp::parseBandReply(ssp::formatBandReply(SpectralBand{401, 999})).value(),
            (SpectralBand{401, 999}));
  EXPECT_EQ(ssp::parseStatusReply(ssp::formatStatusReply(StarSimulatorStatus::fromBits(9))).value().bits(),
            9);
  for (int code : {-100, -108, -222, -350, 301, 302}) {
    EXPECT_EQ(ascii::parseOkReply(ssp::kDialect, ascii::formatErrorReply(ssp::kDialect, code), "x")
                  .error()
                  .deviceCode,
              code);
  }
}

}  // namespace
}  // namespace sb::devices
