#pragma once
// What the runner does about an error value: retry the position, clear an axis fault and repeat
// it, pause the session, abort it, or fail it. Pure: no device is touched here; the runner
// gathers the facts (status bits it read after the error) and acts on the decision. The table
// of rules is in docs/runner.md.

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "analysis/enum_names.h"
#include "analysis/result.h"
#include "db/records.h"
#include "devices/star_simulator_icd.h"
#include "devices/turntable.h"
#include "devices/turntable_icd.h"

namespace sb::acq {

enum class Device { Turntable, StarSimulator, Sensor, Store, Runner };
// The events table's device column.
inline constexpr auto kDeviceNames =
    std::to_array<EnumName<Device>>({{Device::Turntable, "turntable"},
                                     {Device::StarSimulator, "star_simulator"},
                                     {Device::Sensor, "sensor"},
                                     {Device::Store, "store"},
                                     {Device::Runner, "runner"}});
static_assert(listsEveryEnumerator(kDeviceNames));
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
inline constexpr auto kOperationNames =
    std::to_array<EnumName<Operation>>({{Operation::Setup, "setup"},
                                        {Operation::Move, "move"},
                                        {Operation::Query, "query"},
                                        {Operation::WaitStable, "wait_stable"},
                                        {Operation::ReadFrame, "read_frame"},
                                        {Operation::Sampling, "sampling"},
                                        {Operation::Store, "store"},
                                        {Operation::Finish, "finish"}});
static_assert(listsEveryEnumerator(kOperationNames));
std::string_view toString(Operation operation);

enum class FaultAction {
  Retry,               // measure the position again (a new attempt, re-approached)
  ClearAxisAndRepeat,  // Turntable::clearFault on the faulted axis, then measure it again
  Pause,               // stop measuring; the session is marked paused with the reason (resumable)
  Abort,               // stop requested: the session is marked aborted
  Fail,                // the store is unusable: the session cannot continue at all
};
inline constexpr auto kFaultActionNames =
    std::to_array<EnumName<FaultAction>>({{FaultAction::Retry, "retry"},
                                          {FaultAction::ClearAxisAndRepeat, "clear_axis_and_repeat"},
                                          {FaultAction::Pause, "pause"},
                                          {FaultAction::Abort, "abort"},
                                          {FaultAction::Fail, "fail"}});
static_assert(listsEveryEnumerator(kFaultActionNames));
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
// The stored strings (docs/runner.md has the table).
inline constexpr auto kFaultKindNames =
    std::to_array<EnumName<FaultKind>>({{FaultKind::StopRequested, "stop_requested"},
                                        {FaultKind::StoreError, "store_error"},
                                        {FaultKind::EmergencyStop, "emergency_stop"},
                                        {FaultKind::LampFailure, "lamp_failure"},
                                        {FaultKind::OverTemperature, "over_temperature"},
                                        {FaultKind::AxisFault, "axis_fault"},
                                        {FaultKind::RepeatedFailures, "repeated_failures"},
                                        {FaultKind::Timeout, "timeout"},
                                        {FaultKind::ProtocolError, "protocol_error"},
                                        {FaultKind::Disconnected, "disconnected"},
                                        {FaultKind::IoError, "io_error"},
                                        {FaultKind::TooFewSamples, "too_few_samples"},
                                        {FaultKind::Refused, "refused"},
                                        {FaultKind::UnexpectedError, "unexpected_error"},
                                        {FaultKind::ClearFaultFailed, "clear_fault_failed"},
                                        {FaultKind::StopFailed, "stop_failed"},
                                        {FaultKind::LampOffFailed, "lamp_off_failed"},
                                        {FaultKind::LinkReconnected, "link_reconnected"},
                                        {FaultKind::LinkResync, "link_resync"},
                                        {FaultKind::AxisTargets, "axis_targets"}});
static_assert(listsEveryEnumerator(kFaultKindNames));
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
