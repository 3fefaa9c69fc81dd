#pragma once
// Where the reading commands read: `--db FILE` (the SQLite store) or `--db postgresql://...` (the
// lab's archive, db/archive.h), behind the one interface both implement.

#include <memory>
#include <string>

#include "analysis/result.h"
#include "db/session_reader.h"

namespace sb::app {

// A missing file, a foreign file or an archive without the schema is the user's to fix
// (Errc::Config); an unreachable server stays Errc::Disconnected. Messages never show a password.
Result<std::unique_ptr<db::SessionReader>> openSessionReader(const std::string& dbPathOrUrl);

}  // namespace sb::app
