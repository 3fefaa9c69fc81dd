#pragma once
// What the runner does about an error value: retry the position, clear an axis fault and repeat
// it, pause the session, abort it, or fail it. Pure: no device is touched here; the runner
// gathers the facts (status bits it read after the error) and acts on the decision. The table
// of rules is in docs/runner.md.

#include <optional>
#include <string>
#include <string_view>

#include "analysis/result.h"
#include "db/records.h"
#include "devices/star_simulator_icd.h"
#include "devices/turntable.h"
#include "devices/turntable_icd.h"

namespace sb::acq {

enum class Device { Turntable, StarSimulator, Sensor, Store, Runner };
// "turntable", "star_simulator", "sensor", "store", "runner" (the events table's device column)
std::string_view toString(Device device);

// What the runner was doing when the error came back.
enum class Operation {
  Setup,       // connect, identify, profiles, star simulator set-up
  Move,        // Turntable::move (approach detour or final move)
  Query,       // a read-only exchange (status, state, position)
  WaitStable,  // StarSimulator::waitStable
  ReadFrame,   // StarSensorLink::next
  Sampling,    // the frame bound ran out before enough valid samples (Errc::NotUsable)
  Store,       // SessionWriter / Store
  Finish,      // leaving the instruments at the end
};
std::string_view toString(Operation operation);

enum class FaultAction {
  Retry,               // measure the position again (a new attempt, re-approached)
  ClearAxisAndRepeat,  // Turntable::clearFault on the faulted axis, then measure it again
  Pause,               // stop measuring; the session is marked paused with the reason (resumable)
  Abort,               // stop requested: the session is marked aborted
  Fail,                // the store is unusable: the session cannot continue at all
};
std::string_view toString(FaultAction action);

// An error value with where it came from: what classifyFault() is asked about.
struct Fault {
  Device device = Device::Runner;
  Operation operation = Operation::Query;
  Error error;
};

// The events table's kind of a fault the runner records, and of the runner's own notes.
enum class FaultKind {
  // classifyFault()
  StopRequested,
  StoreError,
  EmergencyStop,
  LampFailure,
  OverTemperature,
  AxisFault,
  RepeatedFailures,
  Timeout,
  ProtocolError,
  Disconnected,
  IoError,
  TooFewSamples,
  Refused,
  UnexpectedError,
  // recorded by the runner itself
  ClearFaultFailed,
  StopFailed,
  LampOffFailed,
  LinkReconnected,
  LinkResync,
  AxisTargets,
};
// "stop_requested", "store_error", ... (the stored strings; docs/runner.md has the table)
std::string_view toString(FaultKind kind);
std::optional<FaultKind> faultKindFromString(std::string_view text);

// What the runner learnt after the error (status bits read back), beyond the error value itself.
struct FaultFacts {
  bool emergencyStop = false;
  std::optional<devices::Axis> faultedAxis;
  bool lampFailure = false;
  bool overTemperature = false;
};

struct FaultContext {
  Device device = Device::Runner;
  Operation operation = Operation::Query;
  Error error;
  FaultFacts facts;
  int attempt = 1;            // attempts made at this position, the failed one included (>= 1)
  int maxAttempts = 3;        // ValidationPolicy::maxAttemptsPerPosition
  int axisFaultsCleared = 0;  // axis faults already cleared at this position
  bool stopRequested = false;
};

struct FaultDecision {
  FaultAction action = FaultAction::Pause;
  db::EventAction eventAction = db::EventAction::Paused;  // what the events table records
  db::Severity severity = db::Severity::Error;
  FaultKind kind = FaultKind::UnexpectedError;
  std::string reason;  // one sentence: for the event's message and the session's status reason
};

// ICD device codes the policy recognises (turntable.md, star-simulator.md).
inline constexpr int kAxisInFaultCode = devices::turntable_icd::kAxisInFault;
inline constexpr int kEmergencyStopCode = devices::turntable_icd::kEmergencyStop;
inline constexpr int kLampFailureCode = devices::star_simulator_icd::kLampFailure;
inline constexpr int kOverTemperatureCode = devices::star_simulator_icd::kOverTemperature;

// At most this many axis faults are cleared at one position before the session pauses.
inline constexpr int kMaxAxisFaultClearsPerPosition = 1;

FaultDecision classifyFault(const FaultContext& context);

}  // namespace sb::acq
