// The simulated star simulator against star-simulator.md, through its bytes, and its light model.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "devices/sim/star_simulator_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

constexpr Nanos ms(double v) {
  return Nanos{static_cast<Nanos::rep>(v * 1e6)};
}

class Host {
 public:
  explicit Host(SimulatedInstrument& instrument) : instrument_(instrument) {}
  std::string send(const std::string& line) {
    instrument_.receive(std::span(reinterpret_cast<const std::uint8_t*>(line.data()), line.size()), now);
    instrument_.receive(std::span(reinterpret_cast<const std::uint8_t*>("\n"), 1), now);
    const auto due = instrument_.nextOutputAt();
    if (!due) return "<no reply>";
    lastLatency = *due - now;
    now = std::max(now, *due);
    std::vector<std::uint8_t> out;
    instrument_.produce(now, out);
    return std::string(out.begin(), out.end());
  }
  Nanos now{0};
  Nanos lastLatency{0};

 private:
  SimulatedInstrument& instrument_;
};

class StarSimulatorSimTest : public ::testing::Test {
 protected:
  StarSimulatorSim sim;
  Host host{sim};
  int status() { return std::stoi(host.send("STAT?")); }
};

TEST_F(StarSimulatorSimTest, IdentityAndPowerUpDefaults) {
  EXPECT_EQ(host.send("*IDN?"), "StarBench,SS-1-SIM,SIM0002,1.0.0\r\n");
  EXPECT_GT(host.lastLatency, Nanos{0});
  EXPECT_LT(host.lastLatency, 100ms);
  EXPECT_EQ(host.send("MAG?"), "4.00\r\n");
  EXPECT_EQ(host.send("BAND?"), "560,820\r\n");
  EXPECT_EQ(host.send("LAMP?"), "OFF\r\n");
  EXPECT_EQ(host.send("STAT?"), "0\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
}

TEST_F(StarSimulatorSimTest, MagnitudeIsRoundedHalfAwayFromZeroAndRangeChecked) {
  EXPECT_EQ(host.send("MAG 2.345"), "OK\r\n");
  EXPECT_EQ(host.send("MAG?"), "2.35\r\n");
  EXPECT_EQ(host.send("MAG -0.125"), "OK\r\n");
  EXPECT_EQ(host.send("MAG?"), "-0.13\r\n");
  EXPECT_EQ(host.send("mag 8"), "OK\r\n");
  EXPECT_EQ(host.send("MAG?"), "8.00\r\n");
  EXPECT_EQ(host.send("MAG -1"), "OK\r\n");
  EXPECT_EQ(host.send("MAG 8.01"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("MAG -1.01"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("MAG nan"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("MAG"), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(host.send("MAG 1,2"), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(host.send("MAG abc"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("MAG?"), "-1.00\r\n");
}

TEST_F(StarSimulatorSimTest, BandIsWholeNanometresInRangeWithLoBelowHi) {
  EXPECT_EQ(host.send("BAND 600,700"), "OK\r\n");
  EXPECT_EQ(host.send("BAND?"), "600,700\r\n");
  EXPECT_EQ(host.send("BAND 700,600"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("BAND 600,600"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("BAND 399,500"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("BAND 500,1001"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("BAND 500.5,600"), "ERR -222,\"Data out of range\"\r\n");
  EXPECT_EQ(host.send("BAND 500"), "ERR -108,\"Parameter not allowed\"\r\n");
  EXPECT_EQ(host.send("BAND 400,1000"), "OK\r\n");
  EXPECT_EQ(host.send("BAND?"), "400,1000\r\n");
}

TEST_F(StarSimulatorSimTest, LampOnSettlesForTheSettleTimeWithABrighteningTransient) {
  EXPECT_EQ(host.send("LAMP ON"), "OK\r\n");
  const Nanos on = host.now - host.lastLatency;
  EXPECT_EQ(host.send("LAMP?"), "ON\r\n");
  EXPECT_EQ(status(), 1);
  const StarLight early = sim.lightAt(on + ms(10));
  EXPECT_TRUE(early.lit);
  EXPECT_GT(early.magnitude, 4.5);  // still fainter than commanded
  host.now = on + ms(1990);
  EXPECT_EQ(status(), 1);
  host.now = on + ms(2000);
  EXPECT_EQ(status(), 3);
  EXPECT_NEAR(sim.lightAt(on + ms(2000)).magnitude, 4.0, 0.002);
  EXPECT_EQ(sim.lightAt(on + ms(60000)).magnitude, 4.0);
  EXPECT_EQ(sim.lightAt(on + ms(60000)).bandLoNm, 560);
  EXPECT_FALSE(sim.lightAt(on - ms(1)).lit);  // the history answers for earlier instants
}

TEST_F(StarSimulatorSimTest, ChangesOfMagnitudeOrBandRestartSettlingButRepeatsDoNot) {
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  host.now += ms(3000);
  ASSERT_EQ(status(), 3);
  ASSERT_EQ(host.send("MAG 5.5"), "OK\r\n");
  const Nanos changed = host.now - host.lastLatency;
  EXPECT_EQ(status(), 1);
  EXPECT_NEAR(sim.lightAt(changed).magnitude, 4.0, 0.01);  // continuous: starts where it was
  host.now = changed + ms(2100);
  EXPECT_EQ(status(), 3);
  EXPECT_NEAR(sim.lightAt(host.now).magnitude, 5.5, 0.002);
  ASSERT_EQ(host.send("MAG 5.50"), "OK\r\n");  // not a change
  EXPECT_EQ(status(), 3);
  ASSERT_EQ(host.send("BAND 500,900"), "OK\r\n");
  EXPECT_EQ(status(), 1);
  EXPECT_EQ(sim.lightAt(host.now).bandHiNm, 900);
  ASSERT_EQ(host.send("LAMP OFF"), "OK\r\n");
  EXPECT_EQ(status(), 0);
  EXPECT_FALSE(sim.lightAt(host.now).lit);
}

TEST_F(StarSimulatorSimTest, SettleTimeIsSettableUpToFiveSeconds) {
  sim.setSettleTime(std::chrono::milliseconds(8000));
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  const Nanos on = host.now - host.lastLatency;
  host.now = on + ms(4990);
  EXPECT_EQ(status(), 1);
  host.now = on + ms(5000);
  EXPECT_EQ(status(), 3);
}

TEST_F(StarSimulatorSimTest, LampFailureRefusesLampOnUntilReset) {
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  sim.injectLampFailure(host.now);
  EXPECT_EQ(status(), 4);
  EXPECT_EQ(host.send("LAMP?"), "OFF\r\n");
  EXPECT_FALSE(sim.lightAt(host.now).lit);
  EXPECT_EQ(host.send("LAMP ON"), "ERR 301,\"Lamp failure\"\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "301,\"Lamp failure\"\r\n");
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_EQ(status(), 0);
  EXPECT_EQ(host.send("LAMP ON"), "OK\r\n");
}

TEST_F(StarSimulatorSimTest, ScheduledLampFailureAndOverTemperatureHappenAtTheirInstantsNotBefore) {
  // The bench file's lamp_failure_at_ms / over_temperature_at_ms used to strike at power-up.
  sim.scheduleLampFailure(ms(10000));
  sim.scheduleOverTemperature(ms(20000));
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  host.now = ms(9000);
  EXPECT_EQ(status() & 12, 0);
  EXPECT_TRUE(sim.lightAt(ms(9999)).lit);
  EXPECT_FALSE(sim.lightAt(ms(10000)).lit);  // dark at the instant, before any command
  host.now = ms(10500);
  EXPECT_EQ(status(), 4);
  EXPECT_FALSE(sim.lightAt(ms(10200)).lit);
  EXPECT_EQ(host.send("LAMP ON"), "ERR 301,\"Lamp failure\"\r\n");
  host.now = ms(20500);
  EXPECT_EQ(status(), 4 | 8);
}

TEST_F(StarSimulatorSimTest, OverTemperatureSwitchesTheLampOffAndClearsOnResetOnceCooled) {
  ASSERT_EQ(host.send("MAG 3"), "OK\r\n");
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  const Nanos hot = host.now;
  sim.injectOverTemperature(hot);
  EXPECT_EQ(status(), 8);
  EXPECT_EQ(host.send("LAMP ON"), "ERR 302,\"Over temperature\"\r\n");
  host.now = hot + ms(10000);
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_EQ(status(), 8);                    // not cooled yet: still over temperature
  EXPECT_EQ(host.send("MAG?"), "4.00\r\n");  // the rest of *RST happened
  host.now = hot + ms(30001);
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_EQ(status(), 0);
  EXPECT_EQ(host.send("LAMP ON"), "OK\r\n");
}

TEST_F(StarSimulatorSimTest, ResetRestoresDefaultsAndClearsTheQueue) {
  ASSERT_EQ(host.send("MAG 6"), "OK\r\n");
  ASSERT_EQ(host.send("BAND 450,650"), "OK\r\n");
  ASSERT_EQ(host.send("LAMP ON"), "OK\r\n");
  ASSERT_EQ(host.send("NOPE"), "ERR -100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("*RST"), "OK\r\n");
  EXPECT_LT(host.lastLatency, 100ms);
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
  EXPECT_EQ(host.send("MAG?"), "4.00\r\n");
  EXPECT_EQ(host.send("BAND?"), "560,820\r\n");
  EXPECT_EQ(host.send("LAMP?"), "OFF\r\n");
}

TEST_F(StarSimulatorSimTest, ErrorQueueOverflowAndOverLengthLines) {
  EXPECT_EQ(host.send(std::string(257, 'M')), "ERR -100,\"Command error\"\r\n");
  for (int i = 0; i < 19; ++i) ASSERT_EQ(host.send("LAMP MAYBE"), "ERR -100,\"Command error\"\r\n");
  for (int i = 0; i < 15; ++i) ASSERT_EQ(host.send("SYST:ERR?"), "-100,\"Command error\"\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "-350,\"Error queue overflow\"\r\n");
  EXPECT_EQ(host.send("SYST:ERR?"), "0,\"No error\"\r\n");
  EXPECT_EQ(host.send(""), "<no reply>");
}

TEST(StarSimulatorSimStability, FluxDriftHasTheConfiguredSigmaAndIsSeeded) {
  StarSimulatorSimSettings settings;
  settings.fluxStabilitySigma = 0.004;
  StarSimulatorSim a(settings);
  StarSimulatorSim b(settings);
  settings.seed = 99;
  StarSimulatorSim c(settings);
  Host ha(a), hb(b), hc(c);
  for (Host* h : {&ha, &hb, &hc}) ASSERT_EQ(h->send("LAMP ON"), "OK\r\n");
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  bool differs = false;
  for (int s = 10; s < 3610; s += 2) {
    const Nanos t = ms(s * 1000.0);
    const double m = a.lightAt(t).magnitude;
    EXPECT_EQ(m, b.lightAt(t).magnitude);
    differs = differs || m != c.lightAt(t).magnitude;
    const double flux = std::pow(10.0, -0.4 * (m - 4.0)) - 1.0;
    sum += flux;
    sum2 += flux * flux;
    ++n;
  }
  const double sigma = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_GT(sigma, 0.0025);
  EXPECT_LT(sigma, 0.005);
  EXPECT_TRUE(differs);
}

TEST(StarSimulatorSimSettings, RefusesBadSettingsNamingTheField) {
  StarSimulatorSimSettings settings;
  settings.settleTime = std::chrono::milliseconds(6000);
  auto ok = settings.validate();
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("settleTime"), std::string::npos);
  settings = {};
  settings.magnitudeOffset = 0.2;
  EXPECT_THROW(StarSimulatorSim{settings}, std::invalid_argument);
}

}  // namespace
}  // namespace sb::devices::sim
