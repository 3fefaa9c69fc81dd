#include "session_source.h"

#include "db/archive.h"
#include "db/store.h"

namespace sb::app {

Result<std::unique_ptr<db::SessionReader>> openSessionReader(const std::string& dbPathOrUrl) {
  if (db::archive::isArchiveUrl(dbPathOrUrl)) {
    auto archive = db::archive::openReader(dbPathOrUrl);
    if (!archive && archive.error().code == Errc::Storage)
      return fail(Errc::Config, "archive: " + archive.error().message);
    return archive;
  }
  auto store = db::Store::openReadOnly(dbPathOrUrl);
  if (!store) return fail(Errc::Config, "store: " + store.error().message);
  return std::unique_ptr<db::SessionReader>(std::make_unique<db::Store>(std::move(*store)));
}

}  // namespace sb::app
