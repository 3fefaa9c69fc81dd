#pragma once
// The end of a session (docs/runner.md, "The end"): the axes stopped unless it completed, the lamp
// as the campaign's [finish] says, the events tied to no position and a last link-counter snapshot
// and clock estimate written, the writer closed, the session's status stored. The runner decides
// how a session ends; this unit leaves it so. Threading: the runner's thread only.

#include <memory>
#include <string>
#include <vector>

#include "acquisition/campaign_config.h"
#include "acquisition/instruments.h"
#include "db/records.h"
#include "db/session_writer.h"
#include "db/store.h"

namespace sb::acq {

// How a session ends: the status it is stored with and why (empty for completed).
struct SessionEnding {
  db::SessionStatus status = db::SessionStatus::Completed;
  std::string reason;
};

class SessionEnd {
 public:
  // Borrowed for the run: the runner's instruments and store; finalLamp is the campaign's.
  SessionEnd(const Instruments& instruments, db::Store& store, FinalLamp finalLamp)
      : instruments_(instruments), store_(store), finalLamp_(finalLamp) {}

  // Ends `session` as `wanted` says and returns how it was left: failed, with the store's error,
  // when the store refused the last records or the status. A device that will not stop or switch
  // its lamp off is a warning in the session's events, not a change of status. `writer` is closed
  // here (without one only the status is stored).
  SessionEnding finish(db::SessionId session, SessionEnding wanted, std::unique_ptr<db::SessionWriter> writer,
                       std::vector<db::EventRecord> looseEvents);

 private:
  Instruments instruments_;
  db::Store& store_;
  FinalLamp finalLamp_;
};

}  // namespace sb::acq
