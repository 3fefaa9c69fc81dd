#pragma once
// The writer of a running session. It owns its own connection and one writer thread fed through
// a bounded queue, so that the sampling thread only ever copies a batch into the queue.
//
// Threading: writePosition(), writeSessionRecords(), flush() and close() may be called from any
// one thread (the runner's). A PositionBatch is stored whole or not at all, so a killed process
// loses at most the positions still queued or in flight.
//
// Group commit: the writer thread takes what is queued when it gets to the queue (bounded by
// WriterOptions) and commits it in one transaction; a lone batch is committed at once, never held
// back to fill a group. A campaign on simulated time thus pays the commit once per group instead
// of once per position; a real-time bench (a position every second or so) commits each position
// on its own, as soon as it arrives.
//
// Errors: bad input (NaN centroid, window of the wrong size, ...) is refused by writePosition()
// itself and nothing is queued. A failure on the writer thread (duplicate position, unknown
// sequence, disk full ...) breaks the writer: the batches before the failed one are committed
// (also those of its own group), the failed batch is rolled back, nothing after it is written, and
// every later call returns that error (with the number of batches dropped after it). The dropped
// positions are not in completedPositions(), so a resumed run measures them again.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>

#include "analysis/result.h"
#include "db/records.h"

namespace sb::db {

struct WriterOptions {
  // Batches waiting for the writer thread; a full queue blocks writePosition() until there is
  // room (at 20 samples a position the thread commits several thousand positions a second).
  std::size_t queueCapacity = 256;
  // The bounds of one group commit: at most this many batches, and no more rows (samples, raw
  // windows, health frames, events, counters, clock estimates) than this unless a single batch
  // has more. They keep a transaction short (what a kill -9 can take with it) and the positions
  // visible to readers soon; past a few dozen positions a larger group saves little more.
  std::size_t maxGroupBatches = 32;
  std::size_t maxGroupRows = 4096;
  Status validate() const;
};

struct WriterStats {
  std::int64_t positionsCommitted = 0;
  std::int64_t samplesCommitted = 0;
  std::size_t maxQueued = 0;  // high-water mark of the queue
  // Transactions committed: equal to the batches committed when every one was alone, fewer when
  // the writer thread found several queued and grouped them.
  std::int64_t transactionsCommitted = 0;
};

class SessionWriter {
 public:
  // The file must already hold the session (Store::createSession) at the current schema version.
  static Result<std::unique_ptr<SessionWriter>> open(const std::filesystem::path& path, SessionId session,
                                                     WriterOptions options = {});
  // Drains the queue and stops the thread; an error at that point is lost, so call close().
  ~SessionWriter();
  SessionWriter(const SessionWriter&) = delete;
  SessionWriter& operator=(const SessionWriter&) = delete;

  // Validates and enqueues. Returns an earlier writer-thread error instead, if there is one.
  Status writePosition(PositionBatch batch);
  Status writeSessionRecords(SessionBatch batch);
  // Waits until everything queued so far is committed (or the writer broke).
  Status flush();
  // flush(), then stops the thread. Later writes are refused.
  Status close();

  WriterStats stats() const;
  SessionId session() const;

 private:
  struct Impl;
  explicit SessionWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::db
