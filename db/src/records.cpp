#include "db/records.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <utility>

namespace sb::db {
namespace {

template <class E, std::size_t N>
Result<E> parseName(std::string_view text, const std::array<std::pair<E, std::string_view>, N>& names,
                    std::string_view what) {
  for (const auto& [value, name] : names) {
    if (name == text) return value;
  }
  return fail(Errc::InvalidArgument, fmt::format("unknown {} \"{}\"", what, text));
}

template <class E, std::size_t N>
std::string_view nameOf(E value, const std::array<std::pair<E, std::string_view>, N>& names) {
  for (const auto& [candidate, name] : names) {
    if (candidate == value) return name;
  }
  return "unknown";
}

constexpr std::array<std::pair<SessionStatus, std::string_view>, 6> kSessionStatusNames = {{
    {SessionStatus::Running, "running"},
    {SessionStatus::Completed, "completed"},
    {SessionStatus::Aborted, "aborted"},
    {SessionStatus::Failed, "failed"},
    {SessionStatus::Paused, "paused"},
    {SessionStatus::Interrupted, "interrupted"},
}};
constexpr std::array<std::pair<PositionStatus, std::string_view>, 2> kPositionStatusNames = {{
    {PositionStatus::Complete, "complete"},
    {PositionStatus::Failed, "failed"},
}};
constexpr std::array<std::pair<Severity, std::string_view>, 3> kSeverityNames = {{
    {Severity::Info, "info"},
    {Severity::Warning, "warning"},
    {Severity::Error, "error"},
}};
constexpr std::array<std::pair<EventAction, std::string_view>, 6> kActionNames = {{
    {EventAction::None, "none"},
    {EventAction::Retried, "retried"},
    {EventAction::Repeated, "repeated"},
    {EventAction::Paused, "paused"},
    {EventAction::Ignored, "ignored"},
    {EventAction::Aborted, "aborted"},
}};

constexpr std::array<std::pair<SettleOutcome, std::string_view>, 3> kSettleOutcomeNames = {{
    {SettleOutcome::Settled, "settled"},
    {SettleOutcome::Capped, "capped"},
    {SettleOutcome::NoNoiseEstimate, "no_noise_estimate"},
}};

}  // namespace

std::string_view toString(SettleOutcome outcome) noexcept {
  return nameOf(outcome, kSettleOutcomeNames);
}
Result<SettleOutcome> parseSettleOutcome(std::string_view text) {
  return parseName(text, kSettleOutcomeNames, "settle outcome");
}

std::string_view toString(SessionStatus status) noexcept {
  return nameOf(status, kSessionStatusNames);
}
std::string_view toString(PositionStatus status) noexcept {
  return nameOf(status, kPositionStatusNames);
}
std::string_view toString(Severity severity) noexcept {
  return nameOf(severity, kSeverityNames);
}
std::string_view toString(EventAction action) noexcept {
  return nameOf(action, kActionNames);
}

Result<SessionStatus> parseSessionStatus(std::string_view text) {
  return parseName(text, kSessionStatusNames, "session status");
}
Result<PositionStatus> parsePositionStatus(std::string_view text) {
  return parseName(text, kPositionStatusNames, "position status");
}
Result<Severity> parseSeverity(std::string_view text) {
  return parseName(text, kSeverityNames, "severity");
}
Result<EventAction> parseEventAction(std::string_view text) {
  return parseName(text, kActionNames, "event action");
}

SampleStats summarize(std::span<const SampleRecord> samples) {
  SampleStats stats;
  stats.count = samples.size();
  if (samples.empty()) return stats;
  // Two passes: centroids sit near 500 px with spreads of thousandths of a pixel, where the
  // one-pass sum of squares would lose most of its digits.
  double sumX = 0.0;
  double sumY = 0.0;
  for (const SampleRecord& sample : samples) {
    sumX += sample.xPx;
    sumY += sample.yPx;
  }
  const double n = static_cast<double>(samples.size());
  stats.meanXPx = sumX / n;
  stats.meanYPx = sumY / n;
  if (samples.size() < 2) return stats;
  double squaresX = 0.0;
  double squaresY = 0.0;
  for (const SampleRecord& sample : samples) {
    squaresX += (sample.xPx - stats.meanXPx) * (sample.xPx - stats.meanXPx);
    squaresY += (sample.yPx - stats.meanYPx) * (sample.yPx - stats.meanYPx);
  }
  stats.stdXPx = std::sqrt(squaresX / (n - 1.0));
  stats.stdYPx = std::sqrt(squaresY / (n - 1.0));
  return stats;
}

}  // namespace sb::db
