#pragma once
// The PostgreSQL archive: sessions from every bench of a lab in one shared database
// (docs/archive.md). A session is identified there by its UUID (store schema 4); the archive's
// own session numbers (`starbench show N --db postgresql://...`) are its own, not a file's.
//
// SQLite stays the source of truth during a run; `push` copies whole sessions (every table that
// belongs to them) into the archive by COPY, one server transaction per session: idempotent (a
// second push adds nothing), resumable (an interrupted push left nothing, the next one does it
// all), incremental (a session still being written is pushed up to its last stored position, the
// rest later), and a row already archived is never overwritten with different content.
//
// URLs are libpq's (postgresql://user@host:port/db?sslmode=require, or keyword=value). Passwords
// come from PGPASSWORD, ~/.pgpass or a service file; every message shows a URL with its password
// redacted.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"
#include "db/session_reader.h"

namespace sb::db::archive {

inline constexpr int kArchiveSchemaVersion = 1;  // the server schema's latest migration

// postgresql://... or postgres://... (what --db and --to take as an archive rather than a file).
bool isArchiveUrl(std::string_view text);
// The URL with its password (user:PASSWORD@ or a password=... parameter) replaced by ***.
std::string redactUrl(std::string_view url);
// The URL's password, or "" (so that messages can scrub it).
std::string urlPassword(std::string_view url);

struct InitReport {
  int fromVersion = 0;  // 0: the schema was created
  int toVersion = 0;
};
// Creates the schema `starbench` on the server, or upgrades it; one transaction per migration,
// serialised against another init at the same time. Refuses a server schema newer than this
// program's. Errc::Disconnected when the server cannot be reached.
Result<InitReport> init(const std::string& url);

struct PushedSession {
  SessionId localId = 0;
  std::string uuid;
  SessionStatus status = SessionStatus::Running;
  std::int64_t positionsAdded = 0;  // new, or failed ones measured again
  std::int64_t samplesAdded = 0;
  std::int64_t rowsAdded = 0;  // every table
  bool statusAdvanced = false;
};

// Pushes `sessions` of the store file (all of them when empty) to the archive at `url`. The file
// is opened as a writer would open it (an older schema is upgraded, giving its sessions UUIDs)
// and read in one snapshot per session. Stops at the first session that fails: Errc::Storage for
// a conflict ("session UUID ... already archived with different ...: not overwritten"), the
// server's refusals; Errc::Disconnected when the server is unreachable or goes away (nothing of
// that session is kept; the next push does it whole).
Result<std::vector<PushedSession>> push(const std::filesystem::path& store,
                                        const std::vector<SessionId>& sessions, const std::string& url);

// The archive as a reader; refuses a server without the schema ("run starbench archive init").
Result<std::unique_ptr<SessionReader>> openReader(const std::string& url);

}  // namespace sb::db::archive
