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

inline constexpr int kArchiveSchemaVersion = 2;  // the server schema's latest migration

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
  std::int64_t positionsAdded = 0;     // new, or failed ones measured again
  std::int64_t positionsArchived = 0;  // the session's positions in the archive after this push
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

// The continuous push of a running session (bench/src/archive_pusher.h): the same push, again and
// again, keeping the file's read connection and the server's connection from one push to the
// next; a connection the server dropped is opened again by the next push.
// Threading: one thread at a time; abort() may be called from any thread.
class Pusher {
 public:
  // Opens the file (read only: it must be at the current schema, as a running session's is); the
  // server is connected to by the first push. `connectTimeoutS` > 0: libpq's connect_timeout
  // unless the URL or PGCONNECT_TIMEOUT sets one.
  static Result<std::unique_ptr<Pusher>> open(const std::filesystem::path& store, const std::string& url,
                                              int connectTimeoutS = 0);
  ~Pusher();
  Pusher(const Pusher&) = delete;
  Pusher& operator=(const Pusher&) = delete;

  const std::string& serverName() const;  // the URL, its password redacted
  // push() of one session; Errc::Disconnected when the server cannot be reached or went away.
  Result<PushedSession> push(SessionId session);
  // The session's positions in the file now.
  Result<std::int64_t> storedPositions(SessionId session);
  // Appends an event to the session in the file (a write transaction of its own, beside the
  // session's writer), at the session's latest host time, so that it sorts after what it follows.
  Status recordEvent(SessionId session, const EventRecord& event);
  // Breaks the server connection: a push blocked on the network returns Disconnected at once.
  void abort();

 private:
  struct Impl;
  explicit Pusher(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The archive as a reader; refuses a server without the schema ("run starbench archive init").
Result<std::unique_ptr<SessionReader>> openReader(const std::string& url);

}  // namespace sb::db::archive
