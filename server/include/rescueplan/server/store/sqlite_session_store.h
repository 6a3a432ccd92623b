// SqliteSessionStore: sessions in one SQLite file (`--store sqlite:PATH`), durable across process
// crashes and restarts on one machine. Every change (create, upload / generation commit, delete,
// a touch that moves the expiry) is one transaction, committed before the call returns, so an
// acknowledged change survives kill -9; with journal_mode=WAL and synchronous=FULL the commit also
// fsyncs the WAL, so it survives a power loss too (docs/decisions.md, "Session stores").
//
// Layout: table `sessions` (id, tenant, generation, absolute expiry in wall-clock Unix ms, bytes of
// the map set and belief, head record), table `map_sets` (id, bit-packed map set) and table
// `beliefs` (id, the mission belief's known overlay, 2 bits per cell), all in the codec's form
// (session_codec.h). An observation rewrites the head and the belief, never the map set. The expiry
// is absolute, so after a restart a session has what was left of its TTL minus the downtime. A
// touch is written only when it moves the expiry by >= 1 s (a Plan at 100 Hz does not fsync 100
// times a second); so after a crash an expiry may be up to 1 s earlier.
//
// The file is opened with locking_mode=EXCLUSIVE: one server process owns it; a second one fails
// to open it ("locked by another process"). Decoded map sets are cached in memory by (id,
// generation), so Plan does not decode per call; the limits are those of MemorySessionStore (the
// count of stored sessions and the sum of their map sets' MemoryBytes).
//
// A full disk: uploads and creates fail with kResourceExhausted naming the disk, and nothing
// changes; deletes still work. The store keeps a reserve file beside the database
// (`PATH-reserve`, SqliteStoreOptions::reserve_bytes of allocated blocks): a delete (or expiry)
// that finds the disk full gives the reserve back to the file system and runs again, then
// checkpoints the WAL so later transactions reuse its space in place. The space a deleted session
// held stays in the file (SQLite's free pages) for later uploads; the file does not shrink. The
// reserve is made again (at open and at each expiry sweep) once the disk has room for it. A
// TTL renewal that finds the disk full is skipped (the read is served; the expiry stays).
//
// Thread-safety: as SessionStore. One mutex guards the connection (held for SQL only, never
// while a map set is built or decoded); Update calls of one session take turns (WriterLocks).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "rescueplan/api/limits.h"
#include "rescueplan/server/store/session_codec.h"
#include "rescueplan/server/store/session_store.h"
#include "rescueplan/server/store/store_common.h"

struct sqlite3;

namespace rescueplan::server {

struct SqliteStoreOptions {
  // What one tenant's sessions may hold (0: no quota).
  TenantQuota quota;
  // Bytes of disk the reserve file holds for deletes on a full disk (--sqlite-reserve-bytes; 0:
  // no reserve). The WAL is checkpointed once it holds a quarter of the reserve (at most SQLite's
  // default of 1,000 pages, 4 MiB; at least 100 pages), so a delete on a full disk and the
  // checkpoint it needs fit in the reserve while the largest session record (its bit-packed map
  // set and belief) stays below the rest of it: 48 MiB for the default of 64 MiB, where a session
  // of the default limits is at most 33 MiB.
  std::int64_t reserve_bytes = std::int64_t(64) << 20;
};

class SqliteSessionStore final : public DurableSessionStore {
 public:
  // Wall-clock Unix milliseconds; tests drive it. Default: the system clock.
  using WallClock = std::function<std::int64_t()>;

  // Opens (creating when missing) the store at `path`. kUnavailable when the file cannot be
  // opened or is locked by another process; kInternal when it is not a rescueplan store.
  // Decoded and committed map sets are charged to `budget` (null: one of its own of
  // limits.max_memory_bytes), as the memory store's are.
  static Result<std::unique_ptr<SqliteSessionStore>> Open(const std::string& path,
                                                          const api::Limits& limits,
                                                          WallClock now = nullptr,
                                                          MemoryBudget* budget = nullptr,
                                                          SqliteStoreOptions options = {});
  ~SqliteSessionStore() override;
  SqliteSessionStore(const SqliteSessionStore&) = delete;
  SqliteSessionStore& operator=(const SqliteSessionStore&) = delete;

  Result<SessionSnapshot> Create(const std::string& tenant, std::string label,
                                 SessionGeometry geometry, std::int64_t ttl_s,
                                 double mismatch_factor = kDefaultMismatchFactor) override;
  Result<SessionSnapshot> Get(const std::string& tenant, const std::string& id) override;
  Status Delete(const std::string& tenant, const std::string& id) override;
  Result<std::vector<SessionSnapshot>> List(const std::string& tenant, const std::string& after,
                                            int limit, std::string* next) override;
  int SweepExpired() override;
  Status Ping() override;
  int session_count() const override;
  std::int64_t memory_bytes() const override;

  // Whether the reserve file is in place (tests).
  bool has_reserve() const;
  // "PATH-reserve".
  std::string reserve_path() const { return path_ + "-reserve"; }

 private:
  struct Row;  // One `sessions` row.
  SqliteSessionStore(sqlite3* db, std::string path, const api::Limits& limits, WallClock now,
                     MemoryBudget* budget, SqliteStoreOptions options);

  Status Init();
  std::int64_t Now() const { return now_(); }
  // The session as stored (no touch), or kNotFound ("unknown" / "expired", deleting it then);
  // another tenant's session reads as unknown.
  Result<Row> ReadLiveLocked(const std::string& tenant, const std::string& id, std::int64_t now);
  Status TouchLocked(Row* row, std::int64_t now);
  // The decoded snapshot of `row`, its map set from the cache or the file.
  Result<SessionSnapshot> Load(const Row& row);
  // One transaction. *moved is never set: the file is this process's alone (EXCLUSIVE), and
  // Update's writer turn keeps the session's other writers out.
  Result<SessionSnapshot> CommitOnce(const std::string& id, const SessionSnapshot& current,
                                     const api::SessionChange& change, bool* moved) override;
  // The session's belief (null when none) at `s`'s generations: the cached copy or decoded
  // from `data`.
  Result<std::shared_ptr<const api::BeliefState>> LoadBelief(const std::string& id,
                                                             const SessionSnapshot& s,
                                                             const std::string& data);
  // The SQL of deleting a session (inside the caller's transaction) ...
  Status DeleteLocked(const std::string& id);
  // ... or in a transaction of its own.
  Status DeleteSessionTxLocked(const std::string& id);
  // ... and, once that committed, the counters and the cache.
  void ForgetLocked(const std::string& id, std::int64_t map_bytes);
  int SweepLocked(std::int64_t now);
  // Runs `tx`, a whole delete transaction; when it fails on a full disk, gives the reserve back
  // to the file system and runs it once more, then checkpoints the WAL (deletes must work on a
  // full disk).
  Status DeleteOnFullDiskLocked(const std::function<Status()>& tx);
  // Allocates the reserve file when it is missing and the disk has room (else leaves none).
  void MakeReserveLocked();
  // Deletes the reserve file; false when there was none.
  bool ReleaseReserveLocked();
  Status Exec(const char* sql);
  // The Status of SQLite result `rc` (sets disk_full_ on SQLITE_FULL).
  Status Error(int rc, const std::string& what) const;

  sqlite3* db_;
  const std::string path_;
  const std::int64_t reserve_bytes_;
  WallClock now_;
  bool has_reserve_ = false;        // Guarded by mu_.
  mutable bool disk_full_ = false;  // Guarded by mu_: the last Error was SQLITE_FULL.
  mutable std::mutex mu_;           // Guards db_ and the two counters.
  int count_ = 0;                   // Rows of `sessions`.
  std::int64_t total_bytes_ = 0;    // Sum of their map_bytes.
  // Decoded beliefs by session id with the belief generation they belong to (guarded by mu_).
  std::map<std::string, std::pair<std::uint64_t, std::shared_ptr<const api::BeliefState>>> beliefs_;
};

}  // namespace rescueplan::server
