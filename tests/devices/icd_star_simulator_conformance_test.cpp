// Black-box conformance of the simulated star simulator against
// ../shared/protocols/star-simulator.md.
//
// Written from the ICD text and the public headers only (not from the implementation): bytes in,
// bytes out, on simulated time. Points the ICD leaves open are not asserted; they are listed at
// the end of the file.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "devices/sim/star_simulator_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

const std::string kOk = "OK";
const std::string kNoError = "0,\"No error\"";
const std::string kErrCommand = "ERR -100,\"Command error\"";
const std::string kErrParameter = "ERR -108,\"Parameter not allowed\"";
const std::string kErrRange = "ERR -222,\"Data out of range\"";
const std::string kErrLampFailure = "ERR 301,\"Lamp failure\"";
const std::string kErrOverTemperature = "ERR 302,\"Over temperature\"";
const std::string kQueuedCommand = "-100,\"Command error\"";
const std::string kQueuedParameter = "-108,\"Parameter not allowed\"";
const std::string kQueuedRange = "-222,\"Data out of range\"";
const std::string kQueuedOverflow = "-350,\"Error queue overflow\"";

constexpr int kBitLampOn = 1;
constexpr int kBitStable = 2;
constexpr int kBitLampFailure = 4;
constexpr int kBitOverTemperature = 8;

constexpr Nanos kReplyWithin = 100ms;  // ICD: one reply line per command within 100 ms
constexpr Nanos kSettleAtMost = 5s;    // ICD: output stable 5.0 s at most after a change

// A host on the serial line, on simulated time with 1 ms steps.
class Host {
 public:
  explicit Host(StarSimulatorSimSettings settings = {}) : sim_(std::move(settings)) {}

  StarSimulatorSim& sim() { return sim_; }
  Nanos now() const { return now_; }
  Nanos sentAt() const { return sentAt_; }

  // Sends raw bytes and collects what comes back within `window` (stops at the first CR LF).
  std::string sendRaw(std::string_view bytes, Nanos window = kReplyWithin) {
    expectSilence();
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    sim_.receive(std::span<const std::uint8_t>(data, bytes.size()), now_);
    sentAt_ = now_;
    std::string got;
    const Nanos deadline = now_ + window;
    std::vector<std::uint8_t> out;
    while (now_ < deadline) {
      now_ += 1ms;
      out.clear();
      sim_.produce(now_, out);
      got.append(out.begin(), out.end());
      if (got.find("\r\n") != std::string::npos) break;
    }
    return got;
  }

  std::string ask(std::string_view command) {
    const std::string got = sendRaw(std::string(command) + "\n");
    if (got.empty()) {
      ADD_FAILURE() << "no reply within 100 ms to '" << command << "'";
      return "<no reply>";
    }
    const auto end = got.find("\r\n");
    if (end == std::string::npos || end + 2 != got.size()) {
      ADD_FAILURE() << "reply to '" << command << "' is not one CR LF terminated line: '" << got << "'";
      return "<bad framing>";
    }
    const std::string text = got.substr(0, end);
    if (text.find_first_of("\r\n") != std::string::npos) {
      ADD_FAILURE() << "stray CR or LF inside the reply to '" << command << "'";
    }
    return text;
  }

  int status() { return std::stoi(ask("STAT?")); }

  void wait(Nanos duration) {
    const Nanos end = now_ + duration;
    std::vector<std::uint8_t> out;
    while (now_ < end) {
      now_ = std::min(end, now_ + 10ms);
      sim_.produce(now_, out);
    }
    EXPECT_TRUE(out.empty()) << "unsolicited bytes: '" << std::string(out.begin(), out.end()) << "'";
  }

  // Waits until `t` has passed (no-op if it has).
  void waitUntil(Nanos t) {
    if (t > now_) wait(t - now_);
  }

  std::vector<std::string> drainErrors(int maxReads = 40) {
    std::vector<std::string> errors;
    for (int i = 0; i < maxReads; ++i) {
      const std::string e = ask("SYST:ERR?");
      if (e == kNoError) return errors;
      errors.push_back(e);
    }
    ADD_FAILURE() << "SYST:ERR? never reported an empty queue";
    return errors;
  }

 private:
  void expectSilence() {
    std::vector<std::uint8_t> out;
    sim_.produce(now_, out);
    EXPECT_TRUE(out.empty()) << "unsolicited bytes: '" << std::string(out.begin(), out.end()) << "'";
  }

  StarSimulatorSim sim_;
  Nanos now_{0};
  Nanos sentAt_{0};
};

// Sends a change (LAMP ON, MAG, BAND) and checks "output stable" is clear right after it and set
// no later than 5.0 s after the reply.
void expectSettlesWithinIcdLimit(Host& host, const std::string& change) {
  ASSERT_EQ(host.ask(change), kOk) << change;
  const Nanos acceptedBy = host.now();
  const int right = host.status();
  EXPECT_NE(right & kBitLampOn, 0) << change;
  EXPECT_EQ(right & kBitStable, 0) << "stable right after " << change;
  host.waitUntil(acceptedBy + kSettleAtMost);
  EXPECT_NE(host.status() & kBitStable, 0) << "not stable 5.0 s after " << change;
}

// ---------------------------------------------------------------------------------------------
// Link and syntax

TEST(IcdStarSimulator, IdentityHasFourNonEmptyCommaSeparatedFields) {
  Host host;
  const std::string idn = host.ask("*IDN?");
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const auto comma = idn.find(',', start);
    fields.push_back(idn.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  ASSERT_EQ(fields.size(), 4u) << idn;
  for (const auto& f : fields) EXPECT_FALSE(f.empty()) << idn;
}

TEST(IcdStarSimulator, EveryReplyEndsWithCrLfAndComesWithin100MsIncludingReset) {
  Host host;
  for (const char* command : {"*IDN?", "*RST", "SYST:ERR?", "MAG?", "MAG 3", "BAND?", "BAND 500,700", "LAMP?",
                              "LAMP ON", "LAMP OFF", "STAT?", "FOO"}) {
    const std::string raw = host.sendRaw(std::string(command) + "\n");
    ASSERT_GE(raw.size(), 2u) << command;
    EXPECT_EQ(raw.substr(raw.size() - 2), "\r\n") << command;
    EXPECT_LE(host.now() - host.sentAt(), kReplyWithin) << command;
  }
}

TEST(IcdStarSimulator, KeywordsAreCaseInsensitive) {
  Host host;
  EXPECT_EQ(host.ask("*rst"), kOk);
  EXPECT_EQ(host.ask("mag?"), "4.00");
  EXPECT_EQ(host.ask("Mag 2.5"), kOk);
  EXPECT_EQ(host.ask("MAG?"), "2.50");
  EXPECT_EQ(host.ask("band?"), "560,820");
  EXPECT_EQ(host.ask("bAnD 500,700"), kOk);
  EXPECT_EQ(host.ask("BAND?"), "500,700");
  EXPECT_EQ(host.ask("lamp?"), "OFF");
  EXPECT_EQ(host.ask("lamp ON"), kOk);
  EXPECT_EQ(host.ask("Lamp?"), "ON");
  EXPECT_EQ(host.ask("stat?").empty(), false);
  EXPECT_EQ(host.ask("syst:err?"), kNoError);
  EXPECT_EQ(host.ask("*idn?"), host.ask("*IDN?"));
}

TEST(IcdStarSimulator, CrBeforeLfIsIgnored) {
  Host host;
  EXPECT_EQ(host.sendRaw("*RST\r\n"), "OK\r\n");
  EXPECT_EQ(host.sendRaw("MAG 5.5\r\n"), "OK\r\n");
  EXPECT_EQ(host.sendRaw("MAG?\r\n"), "5.50\r\n");
  EXPECT_EQ(host.sendRaw("BAND?\r\n"), "560,820\r\n");
}

TEST(IcdStarSimulator, CrElsewhereAndControlBytesAreCommandErrors) {
  Host host;
  EXPECT_EQ(host.ask("MAG?\rX"), kErrCommand);
  EXPECT_EQ(host.ask("LA\rMP?"), kErrCommand);
  EXPECT_EQ(host.ask(std::string("MAG\x01?")), kErrCommand);
  EXPECT_EQ(host.ask(std::string("STAT?\0", 6)), kErrCommand);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(4, kQueuedCommand));
}

TEST(IcdStarSimulator, EmptyLineGetsNoReply) {
  Host host;
  EXPECT_EQ(host.sendRaw("\n", 300ms), "");
  EXPECT_EQ(host.sendRaw("\r\n", 300ms), "");
  EXPECT_EQ(host.sendRaw("\n\n", 300ms), "");
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("*RST"), kOk);
}

TEST(IcdStarSimulator, LineOver256BytesIsAnsweredCommandError) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  std::string tooLong = "MAG 5.";
  tooLong.append(257 - tooLong.size(), '0');
  ASSERT_EQ(tooLong.size(), 257u);
  EXPECT_EQ(host.ask(tooLong), kErrCommand);
  EXPECT_EQ(host.ask("MAG?"), "4.00");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedCommand);

  std::string limit = "MAG 5.";
  limit.append(256 - limit.size(), '0');
  EXPECT_EQ(host.ask(limit), kOk);
  EXPECT_EQ(host.ask("MAG?"), "5.00");

  const std::string chunk(400, 'x');
  EXPECT_EQ(host.sendRaw(chunk, 20ms), "");
  EXPECT_EQ(host.sendRaw(chunk + "\n"), kErrCommand + "\r\n");
  EXPECT_EQ(host.ask("BAND?"), "560,820");
}

TEST(IcdStarSimulator, SemicolonIsACommandError) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("MAG 3;MAG?"), kErrCommand);
  EXPECT_EQ(host.ask("LAMP ON;"), kErrCommand);
  EXPECT_EQ(host.ask(";"), kErrCommand);
  EXPECT_EQ(host.ask("MAG?"), "4.00");
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(3, kQueuedCommand));
}

TEST(IcdStarSimulator, UnknownKeywordsAreCommandErrors) {
  Host host;
  for (const char* line : {"FOO", "FOO?", "IDN?", "*TST?", "*CLS", "SYST:ERROR?", "MAG:FOO", "MAGNITUDE?",
                           "MAGNITUDE 3", "LAMP:ON", "BAND:LO 500", "AX1:POS?", "STAT", "STAT 1"}) {
    EXPECT_EQ(host.ask(line), kErrCommand) << line;
  }
}

TEST(IcdStarSimulator, WrongParameterCountIsParameterNotAllowed) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  for (const char* line : {"MAG", "MAG 1,2", "MAG? 1", "BAND", "BAND 500", "BAND 500,600,700", "BAND? 1",
                           "LAMP", "LAMP ON,OFF", "LAMP? 1", "STAT? 1", "*IDN? 1", "*RST 1", "SYST:ERR? 1"}) {
    EXPECT_EQ(host.ask(line), kErrParameter) << line;
  }
  EXPECT_EQ(host.ask("MAG?"), "4.00");
  EXPECT_EQ(host.ask("BAND?"), "560,820");
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedParameter);
}

// ---------------------------------------------------------------------------------------------
// MAG

TEST(IcdStarSimulator, MagnitudeRangeIsMinusOneToEight) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("MAG -1"), kOk);
  EXPECT_EQ(host.ask("MAG?"), "-1.00");
  EXPECT_EQ(host.ask("MAG 8"), kOk);
  EXPECT_EQ(host.ask("MAG?"), "8.00");
  EXPECT_EQ(host.ask("MAG 0"), kOk);
  EXPECT_EQ(host.ask("MAG?"), "0.00");
  for (const char* line : {"MAG 8.01", "MAG -1.01", "MAG 8.005", "MAG -1.005", "MAG 9", "MAG -2", "MAG 100",
                           "MAG 1e400", "MAG -1e400", "MAG nan", "MAG NAN", "MAG inf", "MAG -inf"}) {
    EXPECT_EQ(host.ask(line), kErrRange) << line;
  }
  EXPECT_EQ(host.ask("MAG?"), "0.00");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedRange);
}

TEST(IcdStarSimulator, MagnitudeRoundsHalfAwayFromZeroToHundredths) {
  Host host;
  struct Case {
    const char* value;
    const char* reads;
  };
  // The halves are exact in binary, so banker's rounding or a plain %.2f (both give 0.12 for
  // 0.125) would show.
  const Case cases[] = {{"0.125", "0.13"},   {"-0.125", "-0.13"}, {"2.375", "2.38"}, {"-0.875", "-0.88"},
                        {"6.625", "6.63"},   {"-0.625", "-0.63"}, {"3.455", "3.46"}, {"7.995", "8.00"},
                        {"5.554", "5.55"},   {"5.556", "5.56"},   {"4.5", "4.50"},   {"-0.999", "-1.00"},
                        {"1.23456", "1.23"}, {"7.9999", "8.00"}};
  for (const auto& c : cases) {
    EXPECT_EQ(host.ask(std::string("MAG ") + c.value), kOk) << c.value;
    EXPECT_EQ(host.ask("MAG?"), c.reads) << c.value;
  }
}

TEST(IcdStarSimulator, MagnitudeDecimalHalvesRoundAwayFromZero) {
  // The host writes decimal text: 1.005 is a half in the ICD's terms even though the nearest
  // double lies just below it.
  Host host;
  const std::pair<const char*, const char*> cases[] = {{"1.005", "1.01"},   {"2.675", "2.68"},
                                                       {"-0.675", "-0.68"}, {"0.005", "0.01"},
                                                       {"-0.015", "-0.02"}, {"4.015", "4.02"}};
  for (const auto& [value, reads] : cases) {
    EXPECT_EQ(host.ask(std::string("MAG ") + value), kOk) << value;
    EXPECT_EQ(host.ask("MAG?"), reads) << value;
  }
}

TEST(IcdStarSimulator, MagnitudeAcceptsSignAndExponentSyntax) {
  Host host;
  for (const auto& [value, reads] :
       {std::pair{"2.5e0", "2.50"}, std::pair{"25E-1", "2.50"}, std::pair{"+3", "3.00"},
        std::pair{"-5e-1", "-0.50"}, std::pair{"7.5E+0", "7.50"}, std::pair{".25", "0.25"}}) {
    EXPECT_EQ(host.ask(std::string("MAG ") + value), kOk) << value;
    EXPECT_EQ(host.ask("MAG?"), reads) << value;
  }
}

// ---------------------------------------------------------------------------------------------
// BAND

TEST(IcdStarSimulator, BandIsWholeNm400To1000WithLoBelowHi) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("BAND?"), "560,820");
  EXPECT_EQ(host.ask("BAND 400,1000"), kOk);
  EXPECT_EQ(host.ask("BAND?"), "400,1000");
  EXPECT_EQ(host.ask("BAND 450,451"), kOk);
  EXPECT_EQ(host.ask("BAND?"), "450,451");
  for (const char* line :
       {"BAND 500,500", "BAND 600,500", "BAND 399,500", "BAND 500,1001", "BAND 0,1000", "BAND -500,600",
        "BAND 1000,1000", "BAND 400,400", "BAND nan,600", "BAND 500,inf", "BAND 1e400,600", "BAND 500,-inf",
        "BAND 4294967696,4294967796", "BAND 99999999999999999999,600", "BAND 500,18446744073709552616"}) {
    EXPECT_EQ(host.ask(line), kErrRange) << line;
  }
  EXPECT_EQ(host.ask("BAND?"), "450,451");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedRange);
}

// ---------------------------------------------------------------------------------------------
// LAMP, STAT, settling

TEST(IcdStarSimulator, LampOnOffAndQuery) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.status() & kBitLampOn, 0);
  EXPECT_EQ(host.ask("LAMP ON"), kOk);
  EXPECT_EQ(host.ask("LAMP?"), "ON");
  EXPECT_NE(host.status() & kBitLampOn, 0);
  EXPECT_EQ(host.ask("LAMP OFF"), kOk);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.status(), 0);
}

TEST(IcdStarSimulator, StableOnlyAfterSettlingAndWithinFiveSeconds) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
  EXPECT_EQ(host.status(), kBitLampOn | kBitStable);
  expectSettlesWithinIcdLimit(host, "MAG 6.2");
  expectSettlesWithinIcdLimit(host, "BAND 450,900");
  expectSettlesWithinIcdLimit(host, "MAG -0.5");
  // Settled output stays stable without changes.
  host.wait(20s);
  EXPECT_EQ(host.status(), kBitLampOn | kBitStable);
}

TEST(IcdStarSimulator, StableAtMostFiveSecondsWithJitterAndLongSettleSettings) {
  for (std::uint64_t seed : {1u, 7u, 42u, 1234u}) {
    StarSimulatorSimSettings settings;
    settings.seed = seed;
    settings.settleTime = std::chrono::milliseconds{2000};
    settings.settleJitter = std::chrono::milliseconds{3000};
    Host host(settings);
    EXPECT_EQ(host.ask("*RST"), kOk);
    for (int i = 0; i < 3; ++i) {
      expectSettlesWithinIcdLimit(host, i == 0 ? "LAMP ON" : (i == 1 ? "MAG 1.5" : "BAND 700,900"));
    }
  }
  Host host;
  host.sim().setSettleTime(std::chrono::milliseconds{10000});  // longer than the ICD allows
  EXPECT_EQ(host.ask("*RST"), kOk);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
}

TEST(IcdStarSimulator, StableIsClearWithTheLampOff) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  host.wait(10s);
  EXPECT_EQ(host.status() & kBitStable, 0);
  EXPECT_EQ(host.ask("MAG 3"), kOk);
  host.wait(10s);
  EXPECT_EQ(host.status() & (kBitStable | kBitLampOn), 0);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
  EXPECT_EQ(host.ask("LAMP OFF"), kOk);
  EXPECT_EQ(host.status() & (kBitStable | kBitLampOn), 0);
  host.wait(10s);
  EXPECT_EQ(host.status() & (kBitStable | kBitLampOn), 0);
  // Lighting again settles afresh.
  expectSettlesWithinIcdLimit(host, "LAMP ON");
}

TEST(IcdStarSimulator, ResetTurnsTheLampOffAndRestoresDefaults) {
  Host host;
  EXPECT_EQ(host.ask("LAMP ON"), kOk);
  EXPECT_EQ(host.ask("MAG 1.25"), kOk);
  EXPECT_EQ(host.ask("BAND 420,980"), kOk);
  host.wait(6s);
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.ask("MAG?"), "4.00");
  EXPECT_EQ(host.ask("BAND?"), "560,820");
  EXPECT_EQ(host.status(), 0);
}

TEST(IcdStarSimulator, LampFailureRefusesLampOnUntilReset) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
  host.sim().injectLampFailure(host.now());
  const int stat = host.status();
  EXPECT_NE(stat & kBitLampFailure, 0);
  EXPECT_EQ(stat & (kBitLampOn | kBitStable), 0);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.ask("LAMP ON"), kErrLampFailure);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.ask("SYST:ERR?"), "301,\"Lamp failure\"");
  host.wait(60s);
  EXPECT_EQ(host.ask("LAMP ON"), kErrLampFailure);  // only *RST clears it, not time
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.status(), 0);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
}

TEST(IcdStarSimulator, OverTemperatureSwitchesTheLampOffAndClearsOnResetOnceCooled) {
  StarSimulatorSimSettings settings;
  settings.coolDown = std::chrono::milliseconds{3000};
  Host host(settings);
  EXPECT_EQ(host.ask("*RST"), kOk);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
  host.sim().injectOverTemperature(host.now());
  const int stat = host.status();
  EXPECT_NE(stat & kBitOverTemperature, 0);
  EXPECT_EQ(stat & (kBitLampOn | kBitStable), 0);
  EXPECT_EQ(host.ask("LAMP?"), "OFF");
  EXPECT_EQ(host.ask("LAMP ON"), kErrOverTemperature);
  EXPECT_EQ(host.ask("SYST:ERR?"), "302,\"Over temperature\"");
  // Not yet cooled: *RST does not clear it (its own reply is left open by the ICD).
  host.sendRaw("*RST\n");
  EXPECT_NE(host.status() & kBitOverTemperature, 0);
  host.wait(5s);
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.status(), 0);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
}

// ---------------------------------------------------------------------------------------------
// Error queue and refusals

TEST(IcdStarSimulator, ErrorQueueIsOldestFirstAndEmptyReadsNoError) {
  Host host;
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("FOO"), kErrCommand);
  EXPECT_EQ(host.ask("MAG 1,2"), kErrParameter);
  EXPECT_EQ(host.ask("MAG 9"), kErrRange);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedCommand);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedParameter);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedRange);
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
}

TEST(IcdStarSimulator, ErrorQueueHoldsSixteenAndOverflowsWithMinus350) {
  Host host;
  for (int i = 0; i < 16; ++i) EXPECT_EQ(host.ask("MAG 9"), kErrRange);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(16, kQueuedRange));

  EXPECT_EQ(host.ask("MAG 1,2"), kErrParameter);  // the oldest
  for (int i = 0; i < 20; ++i) EXPECT_EQ(host.ask("FOO"), kErrCommand);
  const auto errors = host.drainErrors();
  // SCPI reading: 16 entries with the newest replaced by -350; a 17th appended -350 is not
  // excluded by the ICD's text.
  ASSERT_GE(errors.size(), 16u);
  ASSERT_LE(errors.size(), 17u);
  EXPECT_EQ(errors.front(), kQueuedParameter);
  EXPECT_EQ(errors.back(), kQueuedOverflow);
  for (std::size_t i = 1; i + 1 < errors.size(); ++i) EXPECT_EQ(errors[i], kQueuedCommand) << i;
}

TEST(IcdStarSimulator, RefusedCommandChangesNothing) {
  Host host;
  EXPECT_EQ(host.ask("*RST"), kOk);
  EXPECT_EQ(host.ask("MAG 2.5"), kOk);
  EXPECT_EQ(host.ask("BAND 500,900"), kOk);
  expectSettlesWithinIcdLimit(host, "LAMP ON");
  auto snapshot = [&host] {
    return host.ask("MAG?") + "|" + host.ask("BAND?") + "|" + host.ask("LAMP?") + "|" + host.ask("STAT?");
  };
  const std::string before = snapshot();
  for (const char* line :
       {"MAG 9",         "MAG nan",      "MAG 1,2",           "MAG 3;LAMP OFF", "BAND 600,500",
        "BAND 500",      "BAND 300,900", "BAND 500,900,1000", "LAMP",           "LAMP ON,OFF",
        "LAMP MAYBE",    "MAG abc",      "BAND abc,def",      "MAG 1e999",      "FOO 1",
        "MAG 0x1",       "MAG 1e",       "MAG --1",           "MAG 1 2",        "MAG 3,",
        "BAND 500,,900", "LAMP ON OFF"}) {
    const std::string reply = host.ask(line);
    EXPECT_EQ(reply.rfind("ERR ", 0), 0u) << line << " -> " << reply;
  }
  EXPECT_EQ(snapshot(), before);  // including "output stable" still set: no change restarted settling
}

// Not asserted, because the ICD leaves them open:
// - the power-up state (lamp, MAG, BAND) and whether *RST clears the error queue (the turntable
//   ICD says so, this one does not);
// - whether parameter words (ON/OFF) are case-insensitive; the code for a non-numeric or
//   non-whole parameter ("LAMP MAYBE", "MAG abc", "BAND 500.5,600", "BAND 5e2,6e2");
// - whether the range check of MAG applies before or after rounding (8.004, -1.004);
// - "-0.00" versus "0.00" for a tiny negative magnitude;
// - whether a MAG or BAND that does not change the value restarts settling; LAMP ON when on;
// - what *RST answers while the source has not cooled yet (only that 302 stays set is checked);
// - the earliest time "output stable" may come (only "clear right after" and "set by 5.0 s").

}  // namespace
}  // namespace sb::devices::sim
