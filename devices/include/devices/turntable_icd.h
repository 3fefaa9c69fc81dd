#pragma once
// The numbers of the turntable controller's ICD (../shared/protocols/turntable.md), once, for
// every side that needs them: the codec, the driver, the simulated controller, and the
// acquisition code that plans on the turntable's grid and classifies its faults. Constants only,
// so that any target can include it.

#include <chrono>

namespace sb::devices::turntable_icd {

// The link: RS-232 at 115200 baud 8N1, and the same byte stream on a raw TCP port.
inline constexpr int kSerialBaud = 115200;
inline constexpr int kTcpPort = 5025;

// Link timing.
inline constexpr std::chrono::milliseconds kReplyTimeout{50};
inline constexpr std::chrono::milliseconds kResetTimeout{2000};  // *RST
inline constexpr std::chrono::milliseconds kResyncWait{200};     // after a reply timeout

// Positions are on this grid (commanded targets and the encoder alike).
inline constexpr double kResolutionDeg = 0.00001;
// 1 / kResolutionDeg, exactly (the division is not exact in binary).
inline constexpr double kStepsPerDeg = 100000.0;

// Static parameter ranges: 0 < rate <= max, 0 < acc <= max, 0 < win <= max, 0 <= dwell <= max.
inline constexpr double kMaxRateDegPerS = 50.0;
inline constexpr double kMaxAccelDegPerS2 = 200.0;
inline constexpr double kMaxWindowDeg = 1.0;
inline constexpr int kMaxDwellMs = 10000;

// The controller's own error codes (the codes both ASCII ICDs share are in ascii_line.h).
inline constexpr int kAxisInFault = 201;
inline constexpr int kAxisNotEnabled = 202;
inline constexpr int kEmergencyStop = 203;
inline constexpr int kNotAllowedWhileMoving = 204;

}  // namespace sb::devices::turntable_icd
