// AsciiExchange's handshake option: with AsciiHandshake::none() a controller that knows neither
// *IDN? nor SYST:ERR? works over the exchange, and with a handshake of its own its queries are
// the ones sent. The controller is a small AsciiInstrument on a LoopbackTransport, so the bytes
// the exchange writes are the ones checked.

#include "devices/ascii_exchange.h"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "devices/ascii_line.h"
#include "devices/sim/ascii_instrument.h"
#include "devices/sim/loopback_transport.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

constexpr std::array<ascii::DeviceError, 1> kLampErrors{{{7, "Lamp busy", false}}};
constexpr ascii::Dialect kLampDialect{"lamp", kLampErrors};

// A controller of another dialect: "ID" names it, "V <n>" sets a value, "V?" reads it, "E?" pops
// its error queue. Every line it got is kept.
class LampController final : public sim::AsciiInstrument {
 public:
  LampController() : AsciiInstrument(kLampDialect, 2ms) {}
  std::vector<std::string> lines;

 private:
  std::optional<Answer> answer(std::string_view line, Nanos /*now*/) override {
    lines.emplace_back(line);
    auto lexed = ascii::lexCommandLine(line);
    if (!lexed) return Answer{refuse(lexed.error()), replyLatency()};
    if (!*lexed) return std::nullopt;
    const ascii::CommandLine& command = **lexed;
    const auto reply = [&](std::string text) { return Answer{std::move(text), replyLatency()}; };
    if (command.name() == "ID?" || command.name() == "ID") return reply(ascii::replyLine("LAMP-7"));
    if (command.name() == "E?") return reply(nextQueuedError());
    if (command.name() == "V?") return reply(ascii::replyLine(std::to_string(value_)));
    if (command.name() == "V") {
      if (auto count = ascii::expectParamCount(command, 1); !count) return reply(refuse(count.error()));
      auto v = ascii::parseWholeNumber(command.params[0], 0, 9);
      if (!v) return reply(refuse(v.error()));
      if (*v == 7) return reply(refuse(7));
      value_ = static_cast<int>(*v);
      return reply(ascii::formatOkReply());
    }
    return reply(refuse(ascii::unknownCommand(command)));
  }
  int value_ = 0;
};

Result<int> readValue(AsciiExchange& exchange) {
  return exchange.transact<int>(AsciiRequest{"V?", true, {}, {}}, [](std::string_view r) -> Result<int> {
    const auto v = ascii::readInteger(r);
    if (!v) return tl::unexpected(ascii::unexpectedReply("lamp", "V?", "%d", r));
    return static_cast<int>(*v);
  });
}

Status setValue(AsciiExchange& exchange, int value) {
  const std::string line = "V " + std::to_string(value);
  return exchange.transact<void>(AsciiRequest{line, false, {}, {}}, [&](std::string_view r) {
    return ascii::parseOkReply(kLampDialect, r, line);
  });
}

struct Bench {
  explicit Bench(AsciiHandshake handshake) {
    AsciiExchangeOptions options;
    options.device = "lamp";
    options.handshake = std::move(handshake);
    exchange = std::make_unique<AsciiExchange>(
        std::make_unique<sim::LoopbackTransport>(controller, clock, "lamp"), clock, options);
  }
  SimulatedClock clock;
  LampController controller;
  std::unique_ptr<AsciiExchange> exchange;
};

TEST(AsciiExchangeHandshake, WithoutOneNothingButTheCommandsIsSent) {
  Bench bench(AsciiHandshake::none());
  auto id = bench.exchange->connect();
  ASSERT_TRUE(id) << id.error().message;
  EXPECT_EQ(*id, "");
  ASSERT_TRUE(setValue(*bench.exchange, 3));
  EXPECT_EQ(readValue(*bench.exchange).value(), 3);
  // A refusal comes back as the dialect's error; no error queue is read.
  auto refused = setValue(*bench.exchange, 7);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::DeviceRefused);
  EXPECT_EQ(refused.error().deviceCode, 7);
  EXPECT_TRUE(bench.exchange->lastDrained().empty());
  EXPECT_EQ(bench.controller.lines, (std::vector<std::string>{"V 3", "V?", "V 7"}));
}

TEST(AsciiExchangeHandshake, ItsOwnQueriesIdentifyAndDrainTheErrorQueue) {
  AsciiHandshake handshake;
  handshake.identityQuery = "ID?";
  handshake.isIdentity = [](std::string_view reply) { return reply.substr(0, 5) == "LAMP-"; };
  handshake.identityFormat = "LAMP-<n>";
  handshake.errorQueueQuery = "E?";
  Bench bench(handshake);
  auto id = bench.exchange->connect();
  ASSERT_TRUE(id) << id.error().message;
  EXPECT_EQ(*id, "LAMP-7");
  EXPECT_FALSE(setValue(*bench.exchange, 7));
  ASSERT_EQ(bench.exchange->lastDrained().size(), 1u);
  EXPECT_EQ(bench.exchange->lastDrained()[0], (ascii::CodeText{7, "Lamp busy"}));
  // A resynchronisation asks the identity query and checks the answer.
  ASSERT_TRUE(bench.exchange->resync());
  EXPECT_EQ(bench.controller.lines, (std::vector<std::string>{"ID?", "V 7", "E?", "E?", "ID?"}));
}

TEST(AsciiExchangeHandshake, AnIdentityTheCheckRefusesFailsTheConnect) {
  AsciiHandshake handshake;
  handshake.identityQuery = "ID?";
  handshake.isIdentity = [](std::string_view reply) { return reply == "OTHER"; };
  handshake.identityFormat = "OTHER";
  Bench bench(handshake);
  auto id = bench.exchange->connect();
  ASSERT_FALSE(id);
  EXPECT_EQ(id.error().code, Errc::Protocol);
  EXPECT_NE(id.error().message.find("reply to 'ID?' is not OTHER: 'LAMP-7'"), std::string::npos)
      << id.error().message;
  EXPECT_FALSE(bench.exchange->connected());
}

TEST(AsciiExchangeHandshake, AQueryMustBeOneNonEmptyLine) {
  AsciiExchangeOptions options;
  options.handshake.identityQuery = "";
  EXPECT_FALSE(options.validate());
  options.handshake.identityQuery = "ID?\nID?";
  EXPECT_FALSE(options.validate());
  options.handshake = AsciiHandshake::scpi();
  EXPECT_TRUE(options.validate());
}

}  // namespace
}  // namespace sb::devices
