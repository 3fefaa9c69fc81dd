#pragma once
// Adaptive settling's second look, over the run's recent positions: do the first frames after a
// passing test still carry the move's ringing? The test judges 2W frames against each other and a
// per-frame noise; a ringing that decays slowly next to the test's few frames passes it with its
// tail still in them (measured: 9 % more random error than a long fixed settle on a bench ringing
// for 300 ms at 5 frames a second). Each frame's offset from its position's final mean answers
// what the test cannot: pooled over positions, the frames that follow the pass by j are compared,
// index by index, with the noise of the same positions' later samples. Leading indices whose
// excess is significant are skipped from then on; an index whose excess no longer is, is kept
// again. The decision only ever moves the samples' start later than the test's own. Pure: the
// runner feeds it and reads it (docs/runner.md, "What the test cannot see").

#include <array>
#include <cstddef>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include "db/records.h"

namespace sb::acq {

// The pooled excess at one index: how many positions saw a frame there, and its mean squared
// offset from the position's final mean over the noise of those positions (larger axis), with the
// limits that skip it and that keep it again. About 1 for a frame of pure noise after the test's
// window; the window's own frames, chosen for agreeing with each other, come out a little under.
struct LeadExcess {
  int index = 0;
  int positions = 0;
  double ratio = 0.0;
  double skipLimit = 0.0;
  double keepLimit = 0.0;
  // The same without the position of the largest offset (against its own noise), against the
  // limits of one position fewer. A skip needs both over, keeping again either under: one wild
  // frame neither skips an index nor holds it skipped.
  double ratioWithoutLargest = 0.0;
  double skipLimitWithoutLargest = 0.0;
  double keepLimitWithoutLargest = 0.0;
  bool skips() const { return ratio > skipLimit && ratioWithoutLargest > skipLimitWithoutLargest; }
  bool keeps() const { return ratio <= keepLimit || ratioWithoutLargest <= keepLimitWithoutLargest; }
};

// The quantile of the F distribution (numerator, denominator degrees of freedom) at z standard
// deviations of the normal (Paulson's cube-root approximation; within 1 % of the exact quantile
// where the learner uses it: a numerator of 3 or more, a denominator of 6 or more, 0 <= z <= 2;
// a few % off at a denominator of 6 and z 2.3): the pooled ratio of a frame of pure noise, whose
// denominator, the noise, is itself estimated, stays under it with the normal's probability.
// +inf where the approximation has no answer (a denominator of a few degrees of freedom).
double fRatioLimit(int numeratorDof, double denominatorDof, double z);

// The lead it recommends starts at the minimum and moves by the data: an index is skipped once its
// excess is over the limit at `skipZ` (with and without its largest offset), and kept again once
// it is under the limit at `keepZ` (with or without it; keepZ < skipZ: a frame near a limit does
// not flap).
struct SettleLeadSettings {
  int indices = 12;    // frames judged from the passing window's start: the window and as many after
  int memory = 200;    // the positions pooled, the most recent
  double skipZ = 1.5;  // one-sided significance of an excess that skips a frame
  double keepZ = 1.0;  // of a pooled ratio low enough to keep a skipped frame again
  int minimum = 0;     // never fewer (the configuration's: 2W when the test's frames are not kept)
};

class SettleLeadLearner {
 public:
  explicit SettleLeadLearner(SettleLeadSettings settings);

  // One position that passed the test: its frames from the passing window's first on, those not
  // kept as samples (`dropped`, in order) followed by its samples (`kept`). The reference is the
  // later half of the samples; a position of fewer than kMinimumSamples, one without spread on an
  // axis or with a value that is not finite teaches nothing.
  void learn(std::span<const db::SampleRecord> dropped, std::span<const db::SampleRecord> kept);

  // Frames from the passing window's start not kept as samples.
  int leadFrames() const { return lead_; }
  // Nullopt for an index no position has reached yet.
  std::optional<LeadExcess> excessAt(int index) const;
  int positions() const { return static_cast<int>(recent_.size()); }

  static constexpr int kMinimumPositions = 3;
  static constexpr std::size_t kMinimumSamples = 8;

 private:
  struct Offsets {
    std::vector<std::array<double, 2>> squared;  // per index from the window's start, x and y
    std::array<double, 2> noiseVariance{};  // of the later half, times (1 + 1/L): the offsets' expectation
    int referenceDof = 0;                   // L - 1
  };
  struct Pooled {
    int positions = 0;
    std::array<double, 2> squared{};
    std::array<double, 2> noise{};
    double referenceDof = 0.0;
    // Per axis, the position of the largest squared offset over its noise: that ratio, its
    // offset, its noise, its L - 1.
    std::array<double, 2> largestNormalized{};
    std::array<double, 2> largestSquared{};
    std::array<double, 2> largestNoise{};
    std::array<double, 2> largestDof{};
  };
  void pool();
  void decide();

  SettleLeadSettings settings_;
  std::deque<Offsets> recent_;
  std::vector<Pooled> pooled_;  // per index, over recent_
  double skipAxisZ_ = 0.0;
  double keepAxisZ_ = 0.0;
  int lead_ = 0;
};

}  // namespace sb::acq
