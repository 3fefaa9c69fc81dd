// Black-box conformance of the simulated turntable against ../shared/protocols/turntable.md.
//
// Written from the ICD text and the public headers only (not from the implementation), so that it
// checks the controller the way an independent host would: bytes in, bytes out, on simulated time.
// Points the ICD leaves open are deliberately not asserted; they are listed at the end of the file.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

const std::string kOk = "OK";
const std::string kNoError = "0,\"No error\"";
const std::string kErrCommand = "ERR -100,\"Command error\"";
const std::string kErrParameter = "ERR -108,\"Parameter not allowed\"";
const std::string kErrRange = "ERR -222,\"Data out of range\"";
const std::string kErrFault = "ERR 201,\"Axis in fault\"";
const std::string kErrNotEnabled = "ERR 202,\"Axis not enabled\"";
const std::string kErrEmergency = "ERR 203,\"Emergency stop\"";
const std::string kErrMoving = "ERR 204,\"Not allowed while moving\"";
const std::string kQueuedCommand = "-100,\"Command error\"";
const std::string kQueuedParameter = "-108,\"Parameter not allowed\"";
const std::string kQueuedRange = "-222,\"Data out of range\"";
const std::string kQueuedOverflow = "-350,\"Error queue overflow\"";

constexpr int kBitEnabled = 1;
constexpr int kBitMoving = 2;
constexpr int kBitInPosition = 4;
constexpr int kBitFault = 8;
constexpr int kBitAtLimit = 16;
constexpr int kBitEmergency = 32;

// A host on the serial line, on simulated time with 1 ms steps: what it sees is only the bytes
// the controller emits and when. The simulated axes are configured to power up at 0 deg
// (AxisServoSettings::initialDeg), which is what the "0.000000" expectations below rely on.
class Host {
 public:
  explicit Host(TurntableSimSettings settings = {}) : sim_(std::move(settings)) {}

  TurntableSim& sim() { return sim_; }
  Nanos now() const { return now_; }

  // Sends raw bytes and collects what comes back within `window` (stops at the first CR LF).
  std::string sendRaw(std::string_view bytes, Nanos window = 50ms) {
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

  // One command, one reply line: the reply without its CR LF, or a marker the comparisons catch.
  std::string ask(std::string_view command, Nanos window = 50ms) {
    const std::string got = sendRaw(std::string(command) + "\n", window);
    if (got.empty()) {
      ADD_FAILURE() << "no reply within " << window.count() / 1000000 << " ms to '" << command << "'";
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

  int status(int axis) { return std::stoi(ask("AX" + std::to_string(axis) + ":STAT?")); }
  double number(std::string_view query) { return std::stod(ask(query)); }

  // Lets simulated time pass; the controller must not speak unasked.
  void wait(Nanos duration) {
    const Nanos end = now_ + duration;
    std::vector<std::uint8_t> out;
    while (now_ < end) {
      now_ = std::min(end, now_ + 10ms);
      sim_.produce(now_, out);
    }
    EXPECT_TRUE(out.empty()) << "unsolicited bytes: '" << std::string(out.begin(), out.end()) << "'";
  }

  // Polls STAT? until every bit of `mask` is as in `want`, for at most `limit`.
  bool waitStatus(int axis, int mask, int want, Nanos limit) {
    const Nanos end = now_ + limit;
    while (now_ < end) {
      if ((status(axis) & mask) == want) return true;
      wait(5ms);
    }
    return false;
  }

  // Every ERR line queued so far, oldest first, up to the "No error" that ends the queue.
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

  Nanos sentAt() const { return sentAt_; }

 private:
  void expectSilence() {
    std::vector<std::uint8_t> out;
    sim_.produce(now_, out);
    EXPECT_TRUE(out.empty()) << "unsolicited bytes: '" << std::string(out.begin(), out.end()) << "'";
  }

  TurntableSim sim_;
  Nanos now_{0};
  Nanos sentAt_{0};
};

// Enables AX1 and AX2 (the controller powers up disabled).
void enableBoth(Host& host) {
  ASSERT_EQ(host.ask("AX1:ENAB ON"), kOk);
  ASSERT_EQ(host.ask("AX2:ENAB ON"), kOk);
}

bool isFixed(const std::string& s, int decimals) {
  // [-]digits.digits with exactly `decimals` decimals, as printf("%.Nf") writes it.
  std::size_t i = 0;
  if (i < s.size() && s[i] == '-') ++i;
  const std::size_t intStart = i;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  if (i == intStart || i >= s.size() || s[i] != '.') return false;
  ++i;
  const std::size_t fracStart = i;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i;
  return i == s.size() && static_cast<int>(i - fracStart) == decimals;
}

// ---------------------------------------------------------------------------------------------
// Link and syntax

TEST(IcdTurntable, IdentityHasFourNonEmptyCommaSeparatedFields) {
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

TEST(IcdTurntable, EveryReplyEndsWithCrLfAndComesWithin50Ms) {
  Host host;
  for (const char* command :
       {"*IDN?", "SYST:ERR?", "AX1:POS?", "AX2:TARG?", "AX1:RATE?", "AX2:ACC?", "AX1:WIN?", "AX2:DWEL?",
        "AX1:LIM?", "AX2:STAT?", "AX1:ENAB ON", "AX1:CLR", "AX1:STOP", "STOP", "FOO"}) {
    const std::string raw = host.sendRaw(std::string(command) + "\n");
    ASSERT_GE(raw.size(), 2u) << command;
    EXPECT_EQ(raw.substr(raw.size() - 2), "\r\n") << command;
    EXPECT_LE(host.now() - host.sentAt(), Nanos{50ms}) << command;
  }
}

TEST(IcdTurntable, KeywordsAreCaseInsensitive) {
  Host host;
  const std::string idn = host.ask("*IDN?");
  EXPECT_EQ(host.ask("*idn?"), idn);
  EXPECT_EQ(host.ask("syst:err?"), kNoError);
  EXPECT_EQ(host.ask("Syst:Err?"), kNoError);
  EXPECT_EQ(host.ask("ax1:rate?"), "10.0000");
  EXPECT_EQ(host.ask("aX2:AcC?"), "50.0000");
  EXPECT_EQ(host.ask("ax1:rate 12.5"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "12.5000");
  EXPECT_EQ(host.ask("ax2:lim?"), "-90.0000,90.0000");
  EXPECT_EQ(host.ask("*rst", 2s), kOk);
  EXPECT_EQ(host.ask("Ax1:Rate?"), "10.0000");
}

TEST(IcdTurntable, CrBeforeLfIsIgnored) {
  Host host;
  const std::string idn = host.ask("*IDN?");
  EXPECT_EQ(host.sendRaw("*IDN?\r\n"), idn + "\r\n");
  EXPECT_EQ(host.sendRaw("AX1:RATE 7\r\n"), "OK\r\n");
  EXPECT_EQ(host.ask("AX1:RATE?"), "7.0000");
  EXPECT_EQ(host.sendRaw("AX1:DWEL?\r\n"), "200\r\n");
}

TEST(IcdTurntable, CrElsewhereAndControlBytesAreCommandErrors) {
  // Only a CR right before the LF is ignored; any other CR is part of the line.
  Host host;
  EXPECT_EQ(host.ask("AX1:RATE?\rX"), kErrCommand);
  EXPECT_EQ(host.ask("AX1:\rRATE?"), kErrCommand);
  EXPECT_EQ(host.ask(std::string("AX1:RA\x01TE?")), kErrCommand);
  EXPECT_EQ(host.ask(std::string("*IDN?\xff")), kErrCommand);
  EXPECT_EQ(host.ask(std::string("*IDN?\0", 6)), kErrCommand);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(5, kQueuedCommand));
}

TEST(IcdTurntable, EmptyLineGetsNoReply) {
  Host host;
  EXPECT_EQ(host.sendRaw("\n", 200ms), "");
  EXPECT_EQ(host.sendRaw("\r\n", 200ms), "");
  EXPECT_EQ(host.sendRaw("\n\n\r\n", 200ms), "");
  // Nothing was queued either, and the link is still in step.
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("AX1:DWEL?"), "200");
}

TEST(IcdTurntable, CommandSplitAcrossWritesIsOneCommand) {
  Host host;
  EXPECT_EQ(host.sendRaw("AX1:RA", 20ms), "");
  EXPECT_EQ(host.sendRaw("TE 3", 20ms), "");
  EXPECT_EQ(host.sendRaw("3\n"), "OK\r\n");
  EXPECT_EQ(host.ask("AX1:RATE?"), "33.0000");
}

TEST(IcdTurntable, LineOver256BytesIsDiscardedAndAnsweredCommandError) {
  Host host;
  // A valid command padded to 257 bytes: refused as a whole, nothing applied.
  std::string tooLong = "AX1:RATE 5.";
  tooLong.append(257 - tooLong.size(), '0');
  ASSERT_EQ(tooLong.size(), 257u);
  EXPECT_EQ(host.ask(tooLong), kErrCommand);
  EXPECT_EQ(host.ask("AX1:RATE?"), "10.0000");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedCommand);
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);

  // Exactly 256 bytes is not "longer than 256": accepted.
  std::string limit = "AX1:RATE 5.";
  limit.append(256 - limit.size(), '0');
  ASSERT_EQ(limit.size(), 256u);
  EXPECT_EQ(host.ask(limit), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "5.0000");

  // A very long line arriving in pieces gets one reply, and the next line is read normally.
  const std::string chunk(300, 'A');
  EXPECT_EQ(host.sendRaw(chunk, 20ms), "");
  EXPECT_EQ(host.sendRaw(chunk, 20ms), "");
  EXPECT_EQ(host.sendRaw("\n"), kErrCommand + "\r\n");
  EXPECT_EQ(host.ask("AX1:DWEL?"), "200");
}

TEST(IcdTurntable, SemicolonIsACommandError) {
  Host host;
  EXPECT_EQ(host.ask("*IDN?;*IDN?"), kErrCommand);
  EXPECT_EQ(host.ask("AX1:RATE 5;AX1:ACC 5"), kErrCommand);
  EXPECT_EQ(host.ask("AX1:RATE?;"), kErrCommand);
  EXPECT_EQ(host.ask(";"), kErrCommand);
  EXPECT_EQ(host.ask("AX1:RATE?"), "10.0000");
  EXPECT_EQ(host.ask("AX1:ACC?"), "50.0000");
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(4, kQueuedCommand));
}

TEST(IcdTurntable, UnknownKeywordsAndAxesAreCommandErrors) {
  Host host;
  for (const char* line : {"FOO",         "FOO?",       "*TST?",    "*CLS",          "SYST:ERROR?",
                           "SYSTEM:ERR?", "AX1:FOO",    "AX1:FOO?", "AX1:POSITION?", "AX1:POS:FOO?",
                           "AX3:POS?",    "AX0:POS?",   "AX:POS?",  "AX12:POS?",     "AX3:ENAB ON",
                           "AX3:STOP",    "AX1",        "AX1:",     "ENAB ON",       "POS?",
                           "AX1:STAT",    "AX1:LIM 1,2"}) {
    EXPECT_EQ(host.ask(line), kErrCommand) << line;
  }
  EXPECT_EQ(host.ask("AX1:STAT?"), "0");
}

TEST(IcdTurntable, WrongParameterCountIsParameterNotAllowed) {
  Host host;
  enableBoth(host);
  for (const char* line :
       {"AX1:POS",    "AX1:POS 1,2", "AX1:POS? 5",     "AX1:RATE",   "AX1:RATE 1,2",    "AX1:ACC",
        "AX1:WIN",    "AX1:DWEL",    "AX1:DWEL 10,20", "AX1:ENAB",   "AX1:ENAB ON,OFF", "*IDN? 1",
        "*RST 1",     "SYST:ERR? 1", "AX1:STAT? 1",    "AX1:LIM? 1", "AX1:TARG? 1",     "AX1:RATE? 1",
        "AX1:STOP 1", "AX1:CLR 1",   "STOP 1"}) {
    EXPECT_EQ(host.ask(line), kErrParameter) << line;
  }
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  EXPECT_EQ(host.ask("AX1:RATE?"), "10.0000");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedParameter);
}

TEST(IcdTurntable, NanInfAndOverflowAreDataOutOfRange) {
  Host host;
  enableBoth(host);
  for (const char* line : {"AX1:RATE nan",         "AX1:RATE NaN",        "AX1:RATE inf",
                           "AX1:RATE -inf",        "AX1:RATE 1e400",      "AX1:ACC nan",
                           "AX1:ACC inf",          "AX1:WIN nan",         "AX1:WIN 1e999",
                           "AX1:DWEL nan",         "AX1:DWEL inf",        "AX1:POS nan",
                           "AX1:POS inf",          "AX1:POS -inf",        "AX1:POS 1e309",
                           "AX2:POS -1e309",       "AX1:POS infinity",    "AX1:DWEL 1e10",
                           "AX1:DWEL 2147483848",  "AX1:DWEL 4294967496", "AX1:DWEL 99999999999999999999",
                           "AX1:DWEL -4294967096", "AX1:WIN 1e-400",      "AX1:RATE 1e-400"}) {
    EXPECT_EQ(host.ask(line), kErrRange) << line;
  }
  EXPECT_EQ(host.ask("AX1:RATE?"), "10.0000");
  EXPECT_EQ(host.ask("AX1:WIN?"), "0.000050");
  EXPECT_EQ(host.ask("AX1:DWEL?"), "200");
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedRange);
}

TEST(IcdTurntable, ProfileRangesAreEnforcedAtTheirBounds) {
  Host host;
  struct Case {
    const char* setting;
    const char* query;
    const char* value;
    bool accepted;
    const char* reads;  // the query's reply afterwards
  };
  const Case cases[] = {
      {"AX1:RATE", "AX1:RATE?", "0", false, "10.0000"},
      {"AX1:RATE", "AX1:RATE?", "-1", false, "10.0000"},
      {"AX1:RATE", "AX1:RATE?", "50.0001", false, "10.0000"},
      {"AX1:RATE", "AX1:RATE?", "50", true, "50.0000"},
      {"AX1:RATE", "AX1:RATE?", "0.0001", true, "0.0001"},
      {"AX2:ACC", "AX2:ACC?", "0", false, "50.0000"},
      {"AX2:ACC", "AX2:ACC?", "-5", false, "50.0000"},
      {"AX2:ACC", "AX2:ACC?", "200.001", false, "50.0000"},
      {"AX2:ACC", "AX2:ACC?", "200", true, "200.0000"},
      {"AX1:WIN", "AX1:WIN?", "0", false, "0.000050"},
      {"AX1:WIN", "AX1:WIN?", "-0.001", false, "0.000050"},
      {"AX1:WIN", "AX1:WIN?", "1.000001", false, "0.000050"},
      {"AX1:WIN", "AX1:WIN?", "1", true, "1.000000"},
      {"AX1:WIN", "AX1:WIN?", "0.000123", true, "0.000123"},
      {"AX2:DWEL", "AX2:DWEL?", "-1", false, "200"},
      {"AX2:DWEL", "AX2:DWEL?", "10001", false, "200"},
      {"AX2:DWEL", "AX2:DWEL?", "10000", true, "10000"},
      {"AX2:DWEL", "AX2:DWEL?", "0", true, "0"},
  };
  for (const auto& c : cases) {
    const std::string line = std::string(c.setting) + " " + c.value;
    EXPECT_EQ(host.ask(line), c.accepted ? kOk : kErrRange) << line;
    EXPECT_EQ(host.ask(c.query), c.reads) << line;
  }
}

TEST(IcdTurntable, NumbersAcceptSignAndExponentSyntax) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:RATE 2.5e1"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "25.0000");
  EXPECT_EQ(host.ask("AX1:RATE 1.5E+1"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "15.0000");
  EXPECT_EQ(host.ask("AX1:RATE +12"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "12.0000");
  EXPECT_EQ(host.ask("AX1:WIN 5e-4"), kOk);
  EXPECT_EQ(host.ask("AX1:WIN?"), "0.000500");
  EXPECT_EQ(host.ask("AX1:ACC 1E2"), kOk);
  EXPECT_EQ(host.ask("AX1:ACC?"), "100.0000");
  EXPECT_EQ(host.ask("AX1:ACC .5"), kOk);
  EXPECT_EQ(host.ask("AX1:ACC?"), "0.5000");
  EXPECT_EQ(host.ask("AX2:POS -1.25e1"), kOk);
  EXPECT_EQ(host.ask("AX2:TARG?"), "-12.500000");
  EXPECT_EQ(host.ask("AX2:POS 2.5E-1"), kOk);
  EXPECT_EQ(host.ask("AX2:TARG?"), "0.250000");
  EXPECT_EQ(host.ask("AX1:DWEL 3e2"), kOk);  // a number, integer-valued, in exponent form
  EXPECT_EQ(host.ask("AX1:DWEL?"), "300");
}

TEST(IcdTurntable, QueryFormatsFollowTheTable) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 12.34567"), kOk);
  EXPECT_EQ(host.ask("AX1:TARG?"), "12.345670");
  EXPECT_EQ(host.ask("AX2:POS -45.5"), kOk);
  EXPECT_EQ(host.ask("AX2:TARG?"), "-45.500000");
  EXPECT_EQ(host.ask("AX1:RATE 12.34567"), kErrMoving);  // AX1 is moving now
  EXPECT_EQ(host.ask("SYST:ERR?"), "204,\"Not allowed while moving\"");
  EXPECT_TRUE(isFixed(host.ask("AX1:POS?"), 6));
  EXPECT_TRUE(isFixed(host.ask("AX2:POS?"), 6));
  EXPECT_EQ(host.ask("AX1:LIM?"), "-180.0000,180.0000");
  EXPECT_EQ(host.ask("AX2:LIM?"), "-90.0000,90.0000");
  const std::string stat = host.ask("AX1:STAT?");
  EXPECT_FALSE(stat.empty());
  EXPECT_TRUE(std::all_of(stat.begin(), stat.end(), [](char ch) {
    return std::isdigit(static_cast<unsigned char>(ch));
  })) << stat;
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 10s));
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  EXPECT_EQ(host.ask("AX1:RATE 12.34567"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE?"), "12.3457");
  EXPECT_EQ(host.ask("AX1:DWEL 250"), kOk);
  EXPECT_EQ(host.ask("AX1:DWEL?"), "250");
}

// ---------------------------------------------------------------------------------------------
// Error queue

TEST(IcdTurntable, ErrorQueueIsOldestFirstAndEmptyReadsNoError) {
  Host host;
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("FOO"), kErrCommand);
  EXPECT_EQ(host.ask("AX1:RATE 1,2"), kErrParameter);
  EXPECT_EQ(host.ask("AX1:RATE 99"), kErrRange);
  EXPECT_EQ(host.ask("AX1:POS 1"), kErrNotEnabled);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedCommand);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedParameter);
  EXPECT_EQ(host.ask("SYST:ERR?"), kQueuedRange);
  EXPECT_EQ(host.ask("SYST:ERR?"), "202,\"Axis not enabled\"");
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
}

TEST(IcdTurntable, ErrorQueueHoldsSixteenWithoutOverflow) {
  Host host;
  for (int i = 0; i < 16; ++i)
    EXPECT_EQ(host.ask(i % 2 == 0 ? "FOO" : "AX1:RATE 0"), i % 2 == 0 ? kErrCommand : kErrRange);
  const auto errors = host.drainErrors();
  ASSERT_EQ(errors.size(), 16u);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(errors[i], i % 2 == 0 ? kQueuedCommand : kQueuedRange) << i;
}

TEST(IcdTurntable, MoreThanSixteenErrorsReportOverflow) {
  Host host;
  EXPECT_EQ(host.ask("AX1:RATE 0"), kErrRange);  // the oldest, distinguishable
  for (int i = 0; i < 20; ++i) {
    // The overflowing command itself is still answered with its own error.
    EXPECT_EQ(host.ask("FOO"), kErrCommand);
  }
  const auto errors = host.drainErrors();
  // "Queue depth 16; overflow is code -350": the SCPI reading is 16 entries with the newest
  // replaced by -350; an implementation that appends -350 as a 17th is not excluded by the text.
  ASSERT_GE(errors.size(), 16u);
  ASSERT_LE(errors.size(), 17u);
  EXPECT_EQ(errors.front(), kQueuedRange);
  EXPECT_EQ(errors.back(), kQueuedOverflow);
  for (std::size_t i = 1; i + 1 < errors.size(); ++i) EXPECT_EQ(errors[i], kQueuedCommand) << i;
  // After the overflow has been read out the queue works normally again.
  EXPECT_EQ(host.ask("AX1:RATE 1,2"), kErrParameter);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>{kQueuedParameter});
}

TEST(IcdTurntable, SystErrQueryQueuesNothingItself) {
  Host host;
  for (int i = 0; i < 20; ++i) EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  EXPECT_EQ(host.ask("AX1:DWEL?"), "200");
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
}

// ---------------------------------------------------------------------------------------------
// Power-up, defaults, *RST

TEST(IcdTurntable, PowerUpIsDisabledAtRestWithoutFaultAndDefaults) {
  Host host;
  for (int axis : {1, 2}) {
    const std::string ax = "AX" + std::to_string(axis);
    const int stat = host.status(axis);
    EXPECT_EQ(stat & (kBitEnabled | kBitMoving | kBitFault | kBitEmergency), 0) << ax << " " << stat;
    EXPECT_EQ(host.ask(ax + ":RATE?"), "10.0000");
    EXPECT_EQ(host.ask(ax + ":ACC?"), "50.0000");
    EXPECT_EQ(host.ask(ax + ":WIN?"), "0.000050");
    EXPECT_EQ(host.ask(ax + ":DWEL?"), "200");
    EXPECT_TRUE(isFixed(host.ask(ax + ":POS?"), 6));
    EXPECT_TRUE(isFixed(host.ask(ax + ":TARG?"), 6));
  }
  EXPECT_EQ(host.ask("AX1:LIM?"), "-180.0000,180.0000");
  EXPECT_EQ(host.ask("AX2:LIM?"), "-90.0000,90.0000");
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  // At rest: the encoder does not change over time.
  const std::string pos = host.ask("AX1:POS?");
  host.wait(2s);
  EXPECT_EQ(host.ask("AX1:POS?"), pos);
}

TEST(IcdTurntable, ResetRestoresDefaultsKeepsPositionAndEnableClearsQueue) {
  Host host;
  EXPECT_EQ(host.ask("AX1:ENAB ON"), kOk);  // AX2 stays disabled
  for (const char* ax : {"AX1", "AX2"}) {
    const std::string a = ax;
    EXPECT_EQ(host.ask(a + ":RATE 33"), kOk);
    EXPECT_EQ(host.ask(a + ":ACC 120"), kOk);
    EXPECT_EQ(host.ask(a + ":WIN 0.002"), kOk);
    EXPECT_EQ(host.ask(a + ":DWEL 50"), kOk);
  }
  EXPECT_EQ(host.ask("AX1:POS 10"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  const double before = host.number("AX1:POS?");
  EXPECT_NEAR(before, 10.0, 0.002);
  EXPECT_EQ(host.ask("FOO"), kErrCommand);
  EXPECT_EQ(host.ask("AX2:POS 1"), kErrNotEnabled);

  const std::string raw = host.sendRaw("*RST\n", 2s);
  EXPECT_EQ(raw, "OK\r\n");
  EXPECT_LE(host.now() - host.sentAt(), Nanos{2s});

  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  for (const char* ax : {"AX1", "AX2"}) {
    const std::string a = ax;
    EXPECT_EQ(host.ask(a + ":RATE?"), "10.0000") << a;
    EXPECT_EQ(host.ask(a + ":ACC?"), "50.0000") << a;
    EXPECT_EQ(host.ask(a + ":WIN?"), "0.000050") << a;
    EXPECT_EQ(host.ask(a + ":DWEL?"), "200") << a;
  }
  EXPECT_EQ(host.ask("AX1:LIM?"), "-180.0000,180.0000");
  EXPECT_NEAR(host.number("AX1:POS?"), before, 0.002);  // positions kept (no homing)
  EXPECT_NE(host.status(1) & kBitEnabled, 0);           // enable state kept
  EXPECT_EQ(host.status(2) & kBitEnabled, 0);
  EXPECT_EQ(host.ask("AX2:POS 1"), kErrNotEnabled);
  host.wait(1s);
  EXPECT_NEAR(host.number("AX1:POS?"), before, 0.002);
}

TEST(IcdTurntable, ResetStopsMovingAxes) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 40"), kOk);
  EXPECT_EQ(host.ask("AX2:POS -40"), kOk);
  host.wait(1s);
  ASSERT_NE(host.status(1) & kBitMoving, 0);
  ASSERT_NE(host.status(2) & kBitMoving, 0);
  EXPECT_EQ(host.ask("*RST", 2s), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitMoving, 0, 5s));
  ASSERT_TRUE(host.waitStatus(2, kBitMoving, 0, 5s));
  host.wait(1s);
  const double outer = host.number("AX1:POS?");
  const double inner = host.number("AX2:POS?");
  // Stopped well short of the targets, and staying there.
  EXPECT_GT(outer, 1.0);
  EXPECT_LT(outer, 30.0);
  EXPECT_LT(inner, -1.0);
  EXPECT_GT(inner, -30.0);
  host.wait(5s);
  EXPECT_NEAR(host.number("AX1:POS?"), outer, 0.0001);
  EXPECT_NEAR(host.number("AX2:POS?"), inner, 0.0001);
  EXPECT_NE(host.status(1) & kBitEnabled, 0);
}

TEST(IcdTurntable, ResetAndClearRemoveAFault) {
  Host host;
  enableBoth(host);
  host.sim().injectFollowingError(Axis::Outer, host.now());
  EXPECT_NE(host.status(1) & kBitFault, 0);
  EXPECT_EQ(host.status(2) & kBitFault, 0);
  EXPECT_EQ(host.ask("AX1:POS 5"), kErrFault);
  EXPECT_EQ(host.ask("SYST:ERR?"), "201,\"Axis in fault\"");
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  EXPECT_EQ(host.ask("AX2:POS 1"), kOk);  // the other axis is unaffected
  EXPECT_EQ(host.ask("AX1:CLR"), kOk);
  EXPECT_EQ(host.status(1) & kBitFault, 0);
  EXPECT_EQ(host.ask("AX1:POS 1"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));

  host.sim().injectFollowingError(Axis::Inner, host.now());
  EXPECT_NE(host.status(2) & kBitFault, 0);
  EXPECT_EQ(host.ask("AX2:POS 3"), kErrFault);
  EXPECT_EQ(host.ask("*RST", 2s), kOk);
  EXPECT_EQ(host.status(2) & kBitFault, 0);
  EXPECT_EQ(host.ask("AX2:POS 3"), kOk);
}

TEST(IcdTurntable, FaultStopsTheAxis) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 40"), kOk);
  host.wait(1s);
  host.sim().injectFollowingError(Axis::Outer, host.now());
  ASSERT_TRUE(host.waitStatus(1, kBitMoving, 0, 5s));
  const int stat = host.status(1);
  EXPECT_NE(stat & kBitFault, 0);
  EXPECT_EQ(stat & kBitInPosition, 0);
  const double pos = host.number("AX1:POS?");
  EXPECT_LT(pos, 30.0);
  host.wait(3s);
  EXPECT_NEAR(host.number("AX1:POS?"), pos, 0.0001);
}

TEST(IcdTurntable, ClearWithoutFaultIsAccepted) {
  Host host;
  EXPECT_EQ(host.ask("AX1:CLR"), kOk);
  EXPECT_EQ(host.ask("AX2:CLR"), kOk);
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
}

TEST(IcdTurntable, EmergencyStopRefusesMotionWith203AndSetsBit5) {
  Host host;
  enableBoth(host);
  host.sim().setEmergencyStop(true, host.now());
  EXPECT_NE(host.status(1) & kBitEmergency, 0);
  EXPECT_NE(host.status(2) & kBitEmergency, 0);
  EXPECT_EQ(host.ask("AX1:POS 5"), kErrEmergency);
  EXPECT_EQ(host.ask("SYST:ERR?"), "203,\"Emergency stop\"");
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  host.sim().setEmergencyStop(false, host.now());
  EXPECT_EQ(host.status(1) & kBitEmergency, 0);
  EXPECT_EQ(host.ask("AX1:POS 5"), kOk);
}

// ---------------------------------------------------------------------------------------------
// Enable, motion, status

TEST(IcdTurntable, MoveOfADisabledAxisIsRefusedWith202) {
  Host host;
  EXPECT_EQ(host.ask("AX1:POS 5"), kErrNotEnabled);
  EXPECT_EQ(host.ask("AX2:POS -5"), kErrNotEnabled);
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  EXPECT_EQ(host.ask("AX2:TARG?"), "0.000000");
  host.wait(1s);
  EXPECT_EQ(host.status(1) & kBitMoving, 0);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(2, "202,\"Axis not enabled\""));

  EXPECT_EQ(host.ask("AX1:ENAB ON"), kOk);
  EXPECT_NE(host.status(1) & kBitEnabled, 0);
  EXPECT_EQ(host.ask("AX1:POS 5"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  EXPECT_EQ(host.ask("AX1:ENAB OFF"), kOk);
  EXPECT_EQ(host.status(1) & kBitEnabled, 0);
  EXPECT_EQ(host.ask("AX1:POS 6"), kErrNotEnabled);
  EXPECT_EQ(host.ask("AX1:TARG?"), "5.000000");
}

TEST(IcdTurntable, ProfileChangesAndDisableWhileMovingAreRefusedWith204) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 30"), kOk);
  host.wait(500ms);
  ASSERT_NE(host.status(1) & kBitMoving, 0);
  EXPECT_EQ(host.ask("AX1:RATE 5"), kErrMoving);
  EXPECT_EQ(host.ask("AX1:ACC 20"), kErrMoving);
  EXPECT_EQ(host.ask("AX1:ENAB OFF"), kErrMoving);
  EXPECT_EQ(host.ask("AX1:RATE?"), "10.0000");
  EXPECT_EQ(host.ask("AX1:ACC?"), "50.0000");
  EXPECT_NE(host.status(1) & kBitEnabled, 0);
  // The other axis is at rest: its profile may change.
  EXPECT_EQ(host.ask("AX2:RATE 5"), kOk);
  EXPECT_EQ(host.drainErrors(), std::vector<std::string>(3, "204,\"Not allowed while moving\""));
  // Still moving while it decelerates after a stop.
  EXPECT_EQ(host.ask("AX1:STOP"), kOk);
  EXPECT_EQ(host.ask("AX1:RATE 5"), kErrMoving);
  EXPECT_EQ(host.ask("SYST:ERR?"), "204,\"Not allowed while moving\"");
  // Once at rest the same commands are accepted.
  ASSERT_TRUE(host.waitStatus(1, kBitMoving, 0, 10s));
  EXPECT_EQ(host.ask("AX1:RATE 5"), kOk);
  EXPECT_EQ(host.ask("AX1:ACC 20"), kOk);
  EXPECT_EQ(host.ask("AX1:ENAB OFF"), kOk);
}

TEST(IcdTurntable, RetargetWhileMovingIsAcceptedAndReached) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 30"), kOk);
  host.wait(1s);
  ASSERT_NE(host.status(1) & kBitMoving, 0);
  EXPECT_EQ(host.ask("AX1:POS 5"), kOk);
  EXPECT_EQ(host.ask("AX1:TARG?"), "5.000000");
  EXPECT_EQ(host.ask("SYST:ERR?"), kNoError);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 10s));
  EXPECT_NEAR(host.number("AX1:POS?"), 5.0, 0.00005 + 1e-9);
}

TEST(IcdTurntable, RateAndAccelerationLimitTheMotion) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:RATE 10"), kOk);
  EXPECT_EQ(host.ask("AX1:ACC 50"), kOk);
  EXPECT_EQ(host.ask("AX1:POS 20"), kOk);
  const Nanos start = host.sentAt();
  double last = 0.0;
  while (host.now() - start < 1500ms) {
    const double t = std::chrono::duration<double>(host.now() - start).count();
    const double pos = host.number("AX1:POS?");
    EXPECT_LE(pos, 10.0 * t + 0.001) << "faster than RATE at t=" << t;
    EXPECT_LE(pos, 0.5 * 50.0 * t * t + 0.001) << "faster than ACC at t=" << t;
    EXPECT_GE(pos, last - 1e-9) << "went backwards at t=" << t;
    last = pos;
    host.wait(20ms);
  }
  EXPECT_NE(host.status(1) & kBitMoving, 0);  // 20 deg at 10 deg/s takes more than 2 s
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 10s));
  EXPECT_NEAR(host.number("AX1:POS?"), 20.0, 0.00005 + 1e-9);
}

TEST(IcdTurntable, InPositionOnlyAfterTheDwellInsideTheWindow) {
  Host host;
  enableBoth(host);
  constexpr double kWindowDeg = 0.00005;
  EXPECT_EQ(host.ask("AX1:DWEL 300"), kOk);
  EXPECT_EQ(host.ask("AX1:POS 2"), kOk);
  const Nanos accepted = host.sentAt();
  EXPECT_EQ(host.status(1) & kBitInPosition, 0);

  struct Sample {
    Nanos t;
    double posDeg;
  };
  std::vector<Sample> samples;
  Nanos inPositionAt{-1};
  while (host.now() - accepted < 10s) {
    const double pos = host.number("AX1:POS?");
    samples.push_back({host.now(), pos});
    const int stat = host.status(1);
    if ((stat & kBitInPosition) != 0) {
      EXPECT_EQ(stat & kBitMoving, 0) << "in position while moving";
      inPositionAt = host.now();
      break;
    }
  }
  ASSERT_GE(inPositionAt.count(), 0) << "never in position";
  EXPECT_GE(inPositionAt - accepted, Nanos{300ms});
  // The encoder was inside the window for (about) the last dwell time before the bit came.
  for (const auto& s : samples) {
    if (s.t >= inPositionAt - 300ms + 20ms) {
      EXPECT_NEAR(s.posDeg, 2.0, kWindowDeg + 1e-5) << "outside the window during the dwell";
    }
  }
  // At rest it stays in position.
  for (int i = 0; i < 20; ++i) {
    host.wait(50ms);
    EXPECT_NE(host.status(1) & kBitInPosition, 0);
  }
  // A new target drops it at once; it comes back only after the dwell.
  EXPECT_EQ(host.ask("AX1:POS 2.001"), kOk);
  const Nanos retarget = host.sentAt();
  EXPECT_EQ(host.status(1) & kBitInPosition, 0);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  EXPECT_GE(host.now() - retarget, Nanos{300ms});
  EXPECT_NEAR(host.number("AX1:POS?"), 2.001, kWindowDeg + 1e-9);
}

TEST(IcdTurntable, MovingBitWhileTheMoveRuns) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX2:POS 15"), kOk);
  host.wait(300ms);
  const int stat = host.status(2);
  EXPECT_NE(stat & kBitMoving, 0);
  EXPECT_EQ(stat & kBitInPosition, 0);
  EXPECT_NE(stat & kBitEnabled, 0);
  EXPECT_EQ(host.status(1) & kBitMoving, 0);
  ASSERT_TRUE(host.waitStatus(2, kBitMoving, 0, 10s));
}

TEST(IcdTurntable, AtLimitBitAtEachSoftwareLimit) {
  Host host;
  enableBoth(host);
  for (const char* ax : {"AX1", "AX2"}) {
    EXPECT_EQ(host.ask(std::string(ax) + ":RATE 50"), kOk);
    EXPECT_EQ(host.ask(std::string(ax) + ":ACC 200"), kOk);
  }
  EXPECT_EQ(host.status(1) & kBitAtLimit, 0);
  EXPECT_EQ(host.ask("AX2:POS 90"), kOk);
  EXPECT_EQ(host.ask("AX1:POS -180"), kOk);
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 10s));
  EXPECT_NE(host.status(2) & kBitAtLimit, 0);
  EXPECT_NE(host.status(1) & kBitAtLimit, 0);
  EXPECT_NEAR(host.number("AX2:POS?"), 90.0, 0.00005 + 1e-9);
  EXPECT_NEAR(host.number("AX1:POS?"), -180.0, 0.00005 + 1e-9);

  EXPECT_EQ(host.ask("AX2:POS 89.9"), kOk);
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  EXPECT_EQ(host.status(2) & kBitAtLimit, 0);
  EXPECT_EQ(host.ask("AX2:POS -90"), kOk);
  EXPECT_EQ(host.ask("AX1:POS 180"), kOk);
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 20s));
  EXPECT_NE(host.status(2) & kBitAtLimit, 0);
  EXPECT_NE(host.status(1) & kBitAtLimit, 0);
}

TEST(IcdTurntable, AtLimitMeansWithinTheWindowOfALimit) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX2:RATE 50"), kOk);
  EXPECT_EQ(host.ask("AX2:POS 89.99996"), kOk);  // 0.00004 from the limit, default window 0.00005
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  EXPECT_NE(host.status(2) & kBitAtLimit, 0);
  EXPECT_EQ(host.ask("AX2:POS 89.9998"), kOk);  // 0.0002 from it
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  EXPECT_EQ(host.status(2) & kBitAtLimit, 0);
  EXPECT_EQ(host.ask("AX2:WIN 0.01"), kOk);  // a wider window reaches the limit from here
  host.wait(100ms);
  EXPECT_NE(host.status(2) & kBitAtLimit, 0);
}

TEST(IcdTurntable, EncoderReadsInResolutionSteps) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 1.23457"), kOk);
  EXPECT_EQ(host.ask("AX2:POS -0.77771"), kOk);
  for (int i = 0; i < 100; ++i) {
    for (const char* q : {"AX1:POS?", "AX2:POS?"}) {
      const std::string pos = host.ask(q);
      ASSERT_TRUE(isFixed(pos, 6)) << pos;
      EXPECT_EQ(pos.back(), '0') << "finer than 0.00001 deg: " << pos;
    }
    host.wait(10ms);
  }
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 5s));
}

TEST(IcdTurntable, AngleErrorStaysWithinTheIcdAccuracyAndIsRepeatable) {
  Host host;
  struct Spec {
    Axis axis;
    double minDeg, maxDeg, loArcsec, hiArcsec;
  };
  for (const Spec& spec :
       {Spec{Axis::Outer, -180.0, 180.0, -0.37, 0.08}, Spec{Axis::Inner, -90.0, 90.0, -0.45, 0.34}}) {
    const auto& model = host.sim().errorModel(spec.axis);
    double lo = 1e9;
    double hi = -1e9;
    for (int i = 0; i <= 36000; ++i) {
      const double angle = spec.minDeg + (spec.maxDeg - spec.minDeg) * i / 36000.0;
      const double e = model.errorDeg(angle) * 3600.0;
      lo = std::min(lo, e);
      hi = std::max(hi, e);
      ASSERT_EQ(model.errorDeg(angle), model.errorDeg(angle));  // a function of angle alone
    }
    // The ICD bounds the error; a better frame would conform too, so only the bounds are checked.
    EXPECT_GE(lo, spec.loArcsec - 1e-6) << axisName(spec.axis);
    EXPECT_LE(hi, spec.hiArcsec + 1e-6) << axisName(spec.axis);
    EXPECT_LT(lo, hi) << axisName(spec.axis);  // not an error-free frame: the bench needs one to measure
  }
  // At rest the true angle is the encoder plus that error.
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 33.3"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 10s));
  host.wait(500ms);
  const double encoder = host.sim().encoderDeg(Axis::Outer, host.now());
  const double truth = host.sim().trueAngleDeg(Axis::Outer, host.now());
  EXPECT_NEAR(truth - encoder, host.sim().errorModel(Axis::Outer).errorDeg(encoder), 0.00002);
  EXPECT_NEAR(std::stod(host.ask("AX1:POS?")), encoder, 1e-9);
}

TEST(IcdTurntable, TargetOutsideTheLimitsIsRefusedAndNeverReached) {
  Host host;
  enableBoth(host);
  for (const char* line : {"AX1:POS 180.001", "AX1:POS -180.001", "AX1:POS 360", "AX2:POS 90.001",
                           "AX2:POS -90.001", "AX2:POS 180"}) {
    EXPECT_EQ(host.ask(line), kErrRange) << line;
  }
  EXPECT_EQ(host.ask("AX1:TARG?"), "0.000000");
  EXPECT_EQ(host.ask("AX2:TARG?"), "0.000000");
  host.wait(3s);
  EXPECT_NEAR(host.number("AX1:POS?"), 0.0, 0.0001);
  EXPECT_NEAR(host.number("AX2:POS?"), 0.0, 0.0001);

  // Refused while moving: the running move carries on to its own target.
  EXPECT_EQ(host.ask("AX2:POS 20"), kOk);
  host.wait(500ms);
  EXPECT_EQ(host.ask("AX2:POS 95"), kErrRange);
  EXPECT_EQ(host.ask("AX2:TARG?"), "20.000000");
  ASSERT_TRUE(host.waitStatus(2, kBitInPosition, kBitInPosition, 10s));
  EXPECT_NEAR(host.number("AX2:POS?"), 20.0, 0.00005 + 1e-9);
}

TEST(IcdTurntable, AxisStopDeceleratesAndTargetBecomesThePositionAtRest) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 40"), kOk);
  EXPECT_EQ(host.ask("AX2:POS 40"), kOk);
  host.wait(1s);
  EXPECT_EQ(host.ask("AX1:STOP"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitMoving, 0, 5s));
  EXPECT_NE(host.status(2) & kBitMoving, 0);  // only axis 1 was stopped
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  const double target = host.number("AX1:TARG?");
  const double pos = host.number("AX1:POS?");
  EXPECT_LT(target, 30.0);
  EXPECT_GT(target, 1.0);
  EXPECT_NEAR(pos, target, 0.00005 + 1e-9);
  EXPECT_TRUE(isFixed(host.ask("AX1:TARG?"), 6));
}

TEST(IcdTurntable, StopStopsBothAxes) {
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS -40"), kOk);
  EXPECT_EQ(host.ask("AX2:POS 40"), kOk);
  host.wait(1s);
  EXPECT_EQ(host.ask("STOP"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitMoving, 0, 5s));
  ASSERT_TRUE(host.waitStatus(2, kBitMoving, 0, 5s));
  host.wait(1s);
  const double outer = host.number("AX1:POS?");
  const double inner = host.number("AX2:POS?");
  EXPECT_GT(outer, -30.0);
  EXPECT_LT(inner, 30.0);
  EXPECT_NEAR(host.number("AX1:TARG?"), outer, 0.00005 + 1e-9);
  EXPECT_NEAR(host.number("AX2:TARG?"), inner, 0.00005 + 1e-9);
  host.wait(3s);
  EXPECT_NEAR(host.number("AX1:POS?"), outer, 0.0001);
  EXPECT_EQ(host.ask("AX1:STOP"), kOk);  // at rest: harmless
  EXPECT_EQ(host.ask("STOP"), kOk);
}

TEST(IcdTurntable, ProfileWindowAndDwellMayChangeWhileMoving) {
  // 204 names only RATE, ACC and ENAB OFF; WIN and DWEL have no refusal code while moving.
  Host host;
  enableBoth(host);
  EXPECT_EQ(host.ask("AX1:POS 30"), kOk);
  host.wait(500ms);
  ASSERT_NE(host.status(1) & kBitMoving, 0);
  EXPECT_EQ(host.ask("AX1:WIN 0.001"), kOk);
  EXPECT_EQ(host.ask("AX1:DWEL 100"), kOk);
  EXPECT_EQ(host.ask("AX1:WIN?"), "0.001000");
  EXPECT_EQ(host.ask("AX1:DWEL?"), "100");
  EXPECT_EQ(host.ask("AX1:ENAB ON"), kOk);  // already on: no change, not refused
}

// Every refused command answers ERR and leaves the whole observable state as it was.
TEST(IcdTurntable, RefusedCommandChangesNothing) {
  Host host;
  EXPECT_EQ(host.ask("AX1:ENAB ON"), kOk);
  EXPECT_EQ(host.ask("AX1:POS 3"), kOk);
  ASSERT_TRUE(host.waitStatus(1, kBitInPosition, kBitInPosition, 5s));
  auto snapshot = [&host] {
    std::string s;
    for (const char* ax : {"AX1", "AX2"}) {
      for (const char* q : {":POS?", ":TARG?", ":RATE?", ":ACC?", ":WIN?", ":DWEL?", ":LIM?", ":STAT?"}) {
        s += host.ask(std::string(ax) + q) + "|";
      }
    }
    return s;
  };
  const std::string before = snapshot();
  for (const char* line : {"AX1:RATE 0",    "AX1:RATE 5;AX1:ACC 5",
                           "AX1:RATE 5,6",  "AX1:ACC nan",
                           "AX1:WIN 2",     "AX1:DWEL 10001",
                           "AX1:POS 1e999", "AX1:POS 500",
                           "AX3:RATE 5",    "AX2:POS 1",
                           "AX1:ENAB",      "AX1:ENAB ON,OFF",
                           "AX1:POS 1,2",   "AX2:ACC 201",
                           "AX2:WIN -1",    "AX1:RATE 1e400",
                           "AX1:POS",       "AX1:RATE abc",
                           "AX1:POS 1x",    "AX1:RATE 0x10",
                           "AX1:RATE 1e",   "AX1:RATE --5",
                           "AX1:RATE 5 6",  "AX1:RATE 5,",
                           "AX1:POS 1,,2",  "AX1:ENAB ON OFF",
                           "AX1:DWEL 1e5"}) {
    const std::string reply = host.ask(line);
    EXPECT_EQ(reply.rfind("ERR ", 0), 0u) << line << " -> " << reply;
  }
  EXPECT_EQ(snapshot(), before);
}

// Not asserted, because the ICD leaves them open:
// - whether parameter words (ON/OFF) are case-insensitive like keywords;
// - the code for a non-numeric parameter ("AX1:RATE abc", "ENAB MAYBE"): only that it is refused;
// - a fractional DWEL ("DWEL 12.5"), leading/trailing blanks, blanks around commas;
// - whether -350 replaces the newest entry (SCPI) or is appended as a 17th;
// - the power-up position and whether "in position" is set at power-up on a disabled axis;
// - TARG? right after *RST stopped a move (AXn:STOP defines it, *RST does not);
// - whether STOP / AXn:STOP on a disabled axis is refused;
// - whether the 256-byte limit counts a CR before the LF (tested only with LF endings).

}  // namespace
}  // namespace sb::devices::sim
