#pragma once
// The numbers of the star simulator's ICD (../shared/protocols/star-simulator.md), once, for the
// codec, the driver, the simulated star simulator and the acquisition code that classifies its
// faults. Constants only, so that any target can include it.

#include <chrono>

namespace sb::devices::star_simulator_icd {

// Link timing; the reply timeout holds for *RST too.
// The link: RS-232 at 9600 baud 8N1. The ICD names no TCP port; 5026 is the project's (the
// turntable's 5025 plus one) for a lab's serial-to-network bridge and the served simulator.
inline constexpr int kSerialBaud = 9600;
inline constexpr int kTcpPort = 5026;

inline constexpr std::chrono::milliseconds kReplyTimeout{100};
inline constexpr std::chrono::milliseconds kResyncWait{200};
// "Output stable" comes at most this long after LAMP ON or a change of MAG or BAND.
inline constexpr std::chrono::milliseconds kMaxSettle{5000};

// Magnitude in hundredths (the ICD's resolution): -1.00 .. 8.00.
inline constexpr int kMinMagnitudeCenti = -100;
inline constexpr int kMaxMagnitudeCenti = 800;
// Spectral band edges, whole nm, lo < hi.
inline constexpr int kMinBandNm = 400;
inline constexpr int kMaxBandNm = 1000;

// The star simulator's own error codes (the codes both ASCII ICDs share are in ascii_line.h).
inline constexpr int kLampFailure = 301;
inline constexpr int kOverTemperature = 302;

}  // namespace sb::devices::star_simulator_icd
