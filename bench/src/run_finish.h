#pragma once
// The common tail of every command that runs a campaign (run, resume, replay; commands_run.cpp):
// the analysis of a completed session printed and stored, the closing `session N`, the session's
// lease given back. Returns the exit code.

#include <string_view>

#include "acquisition/runner.h"
#include "db/store.h"

namespace sb::app {

int finishSessionRun(std::string_view command, db::Store& store, const acq::RunOutcome& outcome, bool json,
                     bool quiet);

}  // namespace sb::app
