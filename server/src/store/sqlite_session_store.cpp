// Sessions in a SQLite file: one transaction per change (see sqlite_session_store.h).
#include "rescueplan/server/store/sqlite_session_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "rescueplan/api/safe_text.h"
#include "rescueplan/server/store/store_common.h"

namespace rescueplan::server {
namespace {

// "rpss" (rescueplan session store) in PRAGMA application_id, and the schema version.
constexpr int kApplicationId = 0x72707373;
constexpr int kSchemaVersion = 1;
// A touch is written only when it moves the expiry by at least this much.
constexpr std::int64_t kTouchGranularityMs = 1000;

const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS sessions (
  id TEXT PRIMARY KEY,
  tenant TEXT NOT NULL,
  generation INTEGER NOT NULL,
  expires_ms INTEGER NOT NULL,
  map_bytes INTEGER NOT NULL,
  head BLOB NOT NULL);
CREATE INDEX IF NOT EXISTS sessions_by_expiry ON sessions(expires_ms);
CREATE INDEX IF NOT EXISTS sessions_by_tenant ON sessions(tenant, id);
CREATE TABLE IF NOT EXISTS map_sets (
  id TEXT PRIMARY KEY,
  data BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS beliefs (
  id TEXT PRIMARY KEY,
  data BLOB NOT NULL);
)sql";

// A prepared statement, finalised on destruction.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { rc_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr); }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& Int(int i, std::int64_t v) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& Text(int i, const std::string& v) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_text(s_, i, v.data(), int(v.size()), SQLITE_STATIC);
    return *this;
  }
  Stmt& Blob(int i, const std::string& v) {
    if (rc_ == SQLITE_OK) rc_ = sqlite3_bind_blob64(s_, i, v.data(), v.size(), SQLITE_STATIC);
    return *this;
  }
  // SQLITE_ROW, SQLITE_DONE or an error code (a bind or prepare error comes out here).
  int Step() { return rc_ == SQLITE_OK ? sqlite3_step(s_) : rc_; }
  std::int64_t ColInt(int i) { return sqlite3_column_int64(s_, i); }
  std::string ColBytes(int i) {
    const void* p = sqlite3_column_blob(s_, i);
    const int n = sqlite3_column_bytes(s_, i);
    return p ? std::string(static_cast<const char*>(p), std::size_t(n)) : std::string();
  }

 private:
  sqlite3_stmt* s_ = nullptr;
  int rc_ = SQLITE_OK;
};

bool Done(int rc) { return rc == SQLITE_DONE || rc == SQLITE_ROW; }

}  // namespace

struct SqliteSessionStore::Row {
  std::string id;
  std::uint64_t generation = 0;
  std::int64_t expires_ms = 0;
  std::int64_t map_bytes = 0;
  std::string head;
  std::shared_ptr<const MapSet> cached;  // From the cache, when it had this generation.
  std::optional<std::string> maps;       // Read from the file when the cache did not have it.
  std::string belief;                    // The `beliefs` row's data; empty when none.
};

// One write transaction (BEGIN IMMEDIATE): rolled back unless Commit succeeded.
class SqliteTx {
 public:
  explicit SqliteTx(sqlite3* db) : db_(db) {
    rc_ = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
  }
  ~SqliteTx() {
    if (rc_ == SQLITE_OK && !committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  int begin_rc() const { return rc_; }
  // Ends the transaction now, changing nothing.
  void Rollback() {
    if (rc_ == SQLITE_OK && !committed_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    committed_ = true;
  }
  int Commit() {
    const int rc = sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
    committed_ = rc == SQLITE_OK;
    return rc;
  }

 private:
  sqlite3* db_;
  int rc_;
  bool committed_ = false;
};

Result<std::unique_ptr<SqliteSessionStore>> SqliteSessionStore::Open(const std::string& path,
                                                                     const api::Limits& limits,
                                                                     WallClock now,
                                                                     MemoryBudget* budget,
                                                                     SqliteStoreOptions options) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(
      path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close(db);
    return Status::Unavailable("cannot open the session store 'sqlite:" + path + "': " + why);
  }
  std::unique_ptr<SqliteSessionStore> store(new SqliteSessionStore(
      db, path, limits, now ? std::move(now) : WallClock(WallClockUnixMs), budget, options));
  if (Status s = store->Init(); !s.ok()) return s;
  return store;
}

SqliteSessionStore::SqliteSessionStore(sqlite3* db, std::string path, const api::Limits& limits,
                                       WallClock now, MemoryBudget* budget,
                                       SqliteStoreOptions options)
    : DurableSessionStore(limits, budget, options.quota),
      db_(db),
      path_(std::move(path)),
      reserve_bytes_(options.reserve_bytes),
      now_(std::move(now)) {}

SqliteSessionStore::~SqliteSessionStore() {
  StopSweeper();
  sqlite3_close(db_);
}

Status SqliteSessionStore::Error(int rc, const std::string& what) const {
  const std::string msg = "session store 'sqlite:" + path_ + "': " + what + ": " +
                          sqlite3_errstr(rc) + " (" + sqlite3_errmsg(db_) + ")";
  disk_full_ = (rc & 0xff) == SQLITE_FULL;
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      return Status::Unavailable(msg + "; is another rescueplan-server using this file?");
    case SQLITE_FULL:
      return Status::ResourceExhausted(
          msg +
          "; the disk holding it is full: nothing was changed; delete sessions (DeleteSession "
          "works on a full disk, and later uploads reuse their space) or free disk space");
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
    case SQLITE_READONLY:
    case SQLITE_PERM: return Status::Unavailable(msg);
    default: return Status::Internal(msg);
  }
}

Status SqliteSessionStore::Exec(const char* sql) {
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr);
  return rc == SQLITE_OK ? Status::Ok() : Error(rc, std::string("'") + sql + "' failed");
}

Status SqliteSessionStore::Init() {
  std::lock_guard<std::mutex> lock(mu_);
  sqlite3_extended_result_codes(db_, 1);
  // EXCLUSIVE before the first access: the file is this process's alone and WAL needs no shared
  // memory. synchronous=FULL: every commit fsyncs the WAL (docs/decisions.md, "Session stores").
  if (Status s = Exec("PRAGMA locking_mode=EXCLUSIVE"); !s.ok()) return s;
  if (Status s = Exec("PRAGMA journal_mode=WAL"); !s.ok()) return s;
  if (Status s = Exec("PRAGMA synchronous=FULL"); !s.ok()) return s;
  if (reserve_bytes_ > 0) {
    // The WAL is checkpointed once it holds a quarter of the reserve (SQLite's default of 1,000
    // pages at most), so what a checkpoint still has to write into the database after a full
    // disk (the WAL beyond the last checkpoint, plus the last transaction) fits in the reserve.
    Stmt page(db_, "PRAGMA page_size");
    const std::int64_t page_bytes =
        Done(page.Step()) ? std::max<std::int64_t>(page.ColInt(0), 512) : 4096;
    const std::int64_t pages = std::clamp<std::int64_t>(reserve_bytes_ / 4 / page_bytes, 100, 1000);
    const std::string sql = "PRAGMA wal_autocheckpoint=" + std::to_string(pages);
    if (Status s = Exec(sql.c_str()); !s.ok()) return s;
  }
  SqliteTx tx(db_);  // Takes the exclusive lock now, not at the first request.
  if (tx.begin_rc() != SQLITE_OK) return Error(tx.begin_rc(), "cannot lock the file");
  Stmt app(db_, "PRAGMA application_id");
  std::int64_t app_id = Done(app.Step()) ? app.ColInt(0) : 0;
  Stmt tables(db_, "SELECT count(*) FROM sqlite_master");
  const std::int64_t objects = Done(tables.Step()) ? tables.ColInt(0) : 0;
  if (app_id == 0 && objects == 0) {
    if (Status s = Exec(kSchema); !s.ok()) return s;
    const std::string ids = "PRAGMA application_id=" + std::to_string(kApplicationId) +
                            "; PRAGMA user_version=" + std::to_string(kSchemaVersion);
    if (Status s = Exec(ids.c_str()); !s.ok()) return s;
    app_id = kApplicationId;
  }
  if (app_id != kApplicationId)
    return Status::Internal("'" + path_ + "' is an SQLite file but not a rescueplan session store");
  Stmt version(db_, "PRAGMA user_version");
  const std::int64_t v = Done(version.Step()) ? version.ColInt(0) : -1;
  if (v != kSchemaVersion)
    return Status::Internal("session store '" + path_ + "' has schema version " +
                            std::to_string(v) + "; this build reads version " +
                            std::to_string(kSchemaVersion));
  if (int rc = tx.Commit(); rc != SQLITE_OK) return Error(rc, "cannot create the tables");
  Stmt totals(db_, "SELECT count(*), coalesce(sum(map_bytes), 0) FROM sessions");
  if (!Done(totals.Step())) return Error(sqlite3_errcode(db_), "cannot count the sessions");
  count_ = int(totals.ColInt(0));
  total_bytes_ = totals.ColInt(1);
  SweepLocked(Now());
  if (reserve_bytes_ <= 0) {
    ::unlink(reserve_path().c_str());  // Off: give a reserve of an earlier run back.
  } else {
    MakeReserveLocked();
    if (!has_reserve_)
      spdlog::warn(
          "session store 'sqlite:{}': cannot reserve {} bytes of disk in '{}' (disk full?); "
          "deletes may fail while the disk is full, the reserve is tried again at each sweep",
          path_, reserve_bytes_, reserve_path());
  }
  return Status::Ok();
}

void SqliteSessionStore::MakeReserveLocked() {
  if (reserve_bytes_ <= 0 || has_reserve_) return;
  const std::string p = reserve_path();
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) return;
  // Allocated blocks, not a sparse file: posix_fallocate fails with ENOSPC rather than leave
  // holes. A reserve already in place from an earlier run is kept as it is.
  const int rc = posix_fallocate(fd, 0, off_t(reserve_bytes_));
  if (rc != 0 && ::ftruncate(fd, 0) != 0) {
    // Nothing more to do: the file is removed below.
  }
  ::close(fd);
  if (rc != 0) {
    ::unlink(p.c_str());
    return;
  }
  has_reserve_ = true;
}

bool SqliteSessionStore::ReleaseReserveLocked() {
  if (!has_reserve_) return false;
  has_reserve_ = false;
  return ::unlink(reserve_path().c_str()) == 0;
}

bool SqliteSessionStore::has_reserve() const {
  std::lock_guard<std::mutex> lock(mu_);
  return has_reserve_;
}

Status SqliteSessionStore::DeleteOnFullDiskLocked(const std::function<Status()>& tx) {
  disk_full_ = false;
  Status s = tx();
  if (s.ok() || !disk_full_) return s;
  const bool released = ReleaseReserveLocked();
  if (released)
    spdlog::warn(
        "session store 'sqlite:{}': the disk is full; gave the {} bytes of '{}' back so that "
        "deletes go on (made again once the disk has room)",
        path_, reserve_bytes_, reserve_path());
  for (int attempt = 0; attempt < 2 && !s.ok() && disk_full_; ++attempt) {
    // Without a reserve to give back, a checkpoint may still let the WAL be reused in place.
    if (attempt == 1 || !released)
      sqlite3_exec(db_, "PRAGMA wal_checkpoint(PASSIVE)", nullptr, nullptr, nullptr);
    disk_full_ = false;
    s = tx();
  }
  // Copy the WAL into the database now, so the next transactions overwrite the WAL in place
  // instead of growing it into the space just freed.
  if (s.ok()) sqlite3_exec(db_, "PRAGMA wal_checkpoint(PASSIVE)", nullptr, nullptr, nullptr);
  return s;
}

Status SqliteSessionStore::DeleteSessionTxLocked(const std::string& id) {
  SqliteTx tx(db_);
  if (tx.begin_rc() != SQLITE_OK) return Error(tx.begin_rc(), "cannot delete an expired session");
  if (Status s = DeleteLocked(id); !s.ok()) return s;
  if (int c = tx.Commit(); c != SQLITE_OK) return Error(c, "cannot delete an expired session");
  return Status::Ok();
}

Result<SqliteSessionStore::Row> SqliteSessionStore::ReadLiveLocked(const std::string& tenant,
                                                                   const std::string& id,
                                                                   std::int64_t now) {
  Stmt q(db_, "SELECT generation, expires_ms, map_bytes, head, tenant FROM sessions WHERE id = ?");
  q.Text(1, id);
  const int rc = q.Step();
  if (rc == SQLITE_DONE) return UnknownSession(id);
  if (rc != SQLITE_ROW) return Error(rc, "cannot read session " + api::Quoted(id));
  if (q.ColBytes(4) != tenant) return UnknownSession(id);  // Not even its expiry is revealed.
  Row row;
  row.id = id;
  row.generation = std::uint64_t(q.ColInt(0));
  row.expires_ms = q.ColInt(1);
  row.map_bytes = q.ColInt(2);
  row.head = q.ColBytes(3);
  if (row.expires_ms <= now) {
    if (Status s = DeleteOnFullDiskLocked([&] { return DeleteSessionTxLocked(id); }); !s.ok())
      return s;
    ForgetLocked(id, row.map_bytes);
    return ExpiredSession(id);
  }
  if (row.generation > 0) {
    row.cached = cache_.Find(id, row.generation);
    if (!row.cached) {
      Stmt m(db_, "SELECT data FROM map_sets WHERE id = ?");
      m.Text(1, id);
      const int mrc = m.Step();
      if (mrc != SQLITE_ROW)
        return Error(mrc, "cannot read the map set of session " + api::Quoted(id));
      row.maps = m.ColBytes(0);
    }
    Stmt b(db_, "SELECT data FROM beliefs WHERE id = ?");
    b.Text(1, id);
    const int brc = b.Step();
    if (brc == SQLITE_ROW) row.belief = b.ColBytes(0);
    else if (brc != SQLITE_DONE)
      return Error(brc, "cannot read the belief of session " + api::Quoted(id));
  }
  return row;
}

Status SqliteSessionStore::DeleteLocked(const std::string& id) {
  Stmt b(db_, "DELETE FROM beliefs WHERE id = ?");
  if (int rc = b.Text(1, id).Step(); rc != SQLITE_DONE)
    return Error(rc, "cannot delete " + api::Quoted(id));
  Stmt m(db_, "DELETE FROM map_sets WHERE id = ?");
  if (int rc = m.Text(1, id).Step(); rc != SQLITE_DONE)
    return Error(rc, "cannot delete " + api::Quoted(id));
  Stmt s(db_, "DELETE FROM sessions WHERE id = ?");
  if (int rc = s.Text(1, id).Step(); rc != SQLITE_DONE)
    return Error(rc, "cannot delete " + api::Quoted(id));
  return Status::Ok();
}

void SqliteSessionStore::ForgetLocked(const std::string& id, std::int64_t map_bytes) {
  count_ -= 1;
  total_bytes_ -= map_bytes;
  cache_.Erase(id);
  beliefs_.erase(id);
}

Status SqliteSessionStore::TouchLocked(Row* row, std::int64_t now) {
  SessionSnapshot head;
  if (Status s = DecodeSessionHead(row->head, &head); !s.ok()) return s;
  const std::int64_t expires = now + head.ttl_s * 1000;
  if (expires - row->expires_ms < kTouchGranularityMs) return Status::Ok();
  Stmt u(db_, "UPDATE sessions SET expires_ms = ? WHERE id = ?");
  if (int rc = u.Int(1, expires).Text(2, row->id).Step(); rc != SQLITE_DONE) {
    // A full disk: serve the read, keep the stored expiry (the next touch tries again).
    if ((rc & 0xff) == SQLITE_FULL) return Status::Ok();
    return Error(rc, "cannot renew the TTL of session " + api::Quoted(row->id));
  }
  row->expires_ms = expires;
  return Status::Ok();
}

Result<SessionSnapshot> SqliteSessionStore::Load(const Row& row) {
  SessionSnapshot s;
  if (Status st = DecodeSessionHead(row.head, &s); !st.ok()) return st;
  if (s.generation != row.generation)
    return Status::Internal("session " + api::Quoted(row.id) + ": the stored generation " +
                            std::to_string(row.generation) + " differs from its record's " +
                            std::to_string(s.generation));
  s.id = row.id;
  s.expires_unix_ms = row.expires_ms;
  if (row.generation == 0 || !s.counts) return s;
  s.maps = row.cached;
  if (!s.maps) {
    Result<Reservation> charge =
        cache_.Charge(row.map_bytes, "the map set of session " + api::Quoted(row.id));
    if (!charge.ok()) return charge.status();
    Result<std::shared_ptr<const MapSet>> maps = DecodeMapSet(*row.maps, s.geometry);
    if (!maps.ok())
      return Status::Internal("session " + api::Quoted(row.id) + ": " + maps.status().message());
    s.maps = Attach(std::move(maps).value(), std::move(charge).value());
    cache_.Put(row.id, row.generation, s.maps);
  }
  Result<std::shared_ptr<const api::BeliefState>> belief = LoadBelief(row.id, s, row.belief);
  if (!belief.ok()) return belief.status();
  s.belief = std::move(belief).value();
  return s;
}

Result<std::shared_ptr<const api::BeliefState>> SqliteSessionStore::LoadBelief(
    const std::string& id, const SessionSnapshot& s, const std::string& data) {
  if (data.empty()) return std::shared_ptr<const api::BeliefState>();
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = beliefs_.find(id);
    if (it != beliefs_.end() && it->second.first == s.belief_generation) return it->second.second;
  }
  Result<std::shared_ptr<const api::BeliefState>> decoded =
      DecodeBeliefState(data, s.maps, s.generation);
  if (!decoded.ok())
    return Status::Internal("session " + api::Quoted(id) + ": " + decoded.status().message());
  Result<Reservation> charge =
      cache_.Charge((*decoded)->MemoryBytes(), "the belief of session " + api::Quoted(id));
  if (!charge.ok()) return charge.status();
  std::shared_ptr<const api::BeliefState> state =
      Attach(std::move(decoded).value(), std::move(charge).value());
  std::lock_guard<std::mutex> lock(mu_);
  auto& slot = beliefs_[id];
  if (slot.first <= s.belief_generation) slot = {s.belief_generation, state};
  return state;
}

Result<SessionSnapshot> SqliteSessionStore::Create(const std::string& tenant, std::string label,
                                                   SessionGeometry geometry, std::int64_t ttl_s,
                                                   double mismatch_factor) {
  SessionSnapshot s = NewSession(tenant, std::move(label), geometry, ttl_s, mismatch_factor);
  const EncodedSession record = EncodeSession(s);
  std::lock_guard<std::mutex> lock(mu_);
  const std::int64_t now = Now();
  if (quota_.max_sessions > 0) {
    Stmt t(db_, "SELECT count(*) FROM sessions WHERE tenant = ? AND expires_ms > ?");
    const int trc = t.Text(1, tenant).Int(2, now).Step();
    if (trc != SQLITE_ROW) return Error(trc, "cannot count the tenant's sessions");
    if (t.ColInt(0) >= quota_.max_sessions)
      return TenantSessionQuotaReached(tenant, int(t.ColInt(0)));
  }
  if (count_ >= max_sessions_) SweepLocked(now);
  if (count_ >= max_sessions_) return SessionLimitReached(max_sessions_);
  s.expires_unix_ms = now + ttl_s * 1000;
  for (int attempt = 0;; ++attempt) {
    s.id = RandomSessionId();
    Stmt ins(db_,
             "INSERT INTO sessions (id, tenant, generation, expires_ms, map_bytes, head) "
             "VALUES (?, ?, 0, ?, 0, ?)");
    ins.Text(1, s.id).Text(2, tenant).Int(3, s.expires_unix_ms);
    const int rc = ins.Blob(4, record.head).Step();
    if (rc == SQLITE_DONE) break;
    if ((rc & 0xff) != SQLITE_CONSTRAINT || attempt == 3)
      return Error(rc, "cannot create a session");
  }
  count_ += 1;
  return s;
}

Result<SessionSnapshot> SqliteSessionStore::Get(const std::string& tenant, const std::string& id) {
  Row row;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const std::int64_t now = Now();
    Result<Row> r = ReadLiveLocked(tenant, id, now);
    if (!r.ok()) return r.status();
    row = std::move(r).value();
    if (Status s = TouchLocked(&row, now); !s.ok()) return s;
  }
  return Load(row);
}

Result<SessionSnapshot> SqliteSessionStore::CommitOnce(const std::string& id,
                                                       const SessionSnapshot& current,
                                                       const api::SessionChange& change,
                                                       bool* /*moved*/) {
  // Everything O(cells) happens before the connection is locked.
  const bool new_maps = change.maps != nullptr;
  SessionSnapshot next = NextSnapshot(current, change);
  const EncodedSession record = EncodeSession(next);
  const std::int64_t bytes = record.map_bytes + record.belief_bytes;
  // In memory once committed (the cache): charged now, so a refusal changes nothing.
  if (Status s = ChargeNewPart(&cache_, new_maps, id, record, &next); !s.ok()) return s;

  std::lock_guard<std::mutex> lock(mu_);
  const std::int64_t now = Now();
  SqliteTx tx(db_);
  if (tx.begin_rc() != SQLITE_OK) return Error(tx.begin_rc(), "cannot start the commit");
  Stmt q(db_, "SELECT generation, expires_ms, map_bytes, tenant, head FROM sessions WHERE id = ?");
  const int rc = q.Text(1, id).Step();
  if (rc == SQLITE_DONE || (rc == SQLITE_ROW && q.ColBytes(3) != current.tenant))
    return GoneDuringCall(id);
  if (rc != SQLITE_ROW) return Error(rc, "cannot read session " + api::Quoted(id));
  const std::uint64_t generation = std::uint64_t(q.ColInt(0));
  const std::int64_t old_bytes = q.ColInt(2);
  if (q.ColInt(1) <= now) {
    tx.Rollback();
    if (Status s = DeleteOnFullDiskLocked([&] { return DeleteSessionTxLocked(id); }); !s.ok())
      return s;
    ForgetLocked(id, old_bytes);
    return ExpiredSession(id);
  }
  SessionSnapshot stored;
  if (Status s = DecodeSessionHead(q.ColBytes(4), &stored); !s.ok()) return s;
  if (generation != current.generation || stored.belief_generation != current.belief_generation)
    return ChangedDuringCall(id, current.generation, generation);
  if (quota_.max_bytes > 0) {
    Stmt t(db_,
           "SELECT coalesce(sum(map_bytes), 0) FROM sessions "
           "WHERE tenant = ? AND id != ? AND expires_ms > ?");
    const int trc = t.Text(1, current.tenant).Text(2, id).Int(3, now).Step();
    if (trc != SQLITE_ROW) return Error(trc, "cannot count the tenant's bytes");
    if (t.ColInt(0) + bytes > quota_.max_bytes)
      return TenantMemoryQuotaReached(current.tenant, bytes, t.ColInt(0), quota_.max_bytes);
  }
  const std::int64_t others = total_bytes_ - old_bytes;
  if (others + bytes > max_memory_bytes_)
    return MemoryLimitReached(bytes, others, max_memory_bytes_);
  next.expires_unix_ms = now + next.ttl_s * 1000;
  Stmt u(db_,
         "UPDATE sessions SET generation = ?, expires_ms = ?, map_bytes = ?, head = ? "
         "WHERE id = ?");
  u.Int(1, std::int64_t(next.generation)).Int(2, next.expires_unix_ms).Int(3, bytes);
  if (int c = u.Blob(4, record.head).Text(5, id).Step(); c != SQLITE_DONE)
    return Error(c, "cannot store session " + api::Quoted(id));
  if (new_maps) {  // A belief change leaves the map set's row alone.
    Stmt m(db_, "INSERT OR REPLACE INTO map_sets (id, data) VALUES (?, ?)");
    if (int c = m.Text(1, id).Blob(2, record.maps).Step(); c != SQLITE_DONE)
      return Error(c, "cannot store the map set of " + api::Quoted(id));
  }
  Stmt b(db_, next.belief ? "INSERT OR REPLACE INTO beliefs (id, data) VALUES (?, ?)"
                          : "DELETE FROM beliefs WHERE id = ?");
  b.Text(1, id);
  if (next.belief) b.Blob(2, record.belief);
  if (int c = b.Step(); c != SQLITE_DONE)
    return Error(c, "cannot store the belief of " + api::Quoted(id));
  if (int c = tx.Commit(); c != SQLITE_OK)
    return Error(c, "cannot commit session " + api::Quoted(id));
  total_bytes_ = others + bytes;
  if (new_maps) cache_.Put(id, next.generation, next.maps);
  if (next.belief) beliefs_[id] = {next.belief_generation, next.belief};
  else beliefs_.erase(id);
  return next;
}

Status SqliteSessionStore::Delete(const std::string& tenant, const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  bool expired = false;
  std::int64_t bytes = 0;
  Status done = DeleteOnFullDiskLocked([&]() -> Status {
    SqliteTx tx(db_);
    if (tx.begin_rc() != SQLITE_OK) return Error(tx.begin_rc(), "cannot start the delete");
    Stmt q(db_, "SELECT expires_ms, map_bytes, tenant FROM sessions WHERE id = ?");
    const int rc = q.Text(1, id).Step();
    if (rc == SQLITE_DONE || (rc == SQLITE_ROW && q.ColBytes(2) != tenant))
      return UnknownSession(id);
    if (rc != SQLITE_ROW) return Error(rc, "cannot read session " + api::Quoted(id));
    expired = q.ColInt(0) <= Now();
    bytes = q.ColInt(1);
    if (Status s = DeleteLocked(id); !s.ok()) return s;
    if (int c = tx.Commit(); c != SQLITE_OK)
      return Error(c, "cannot delete session " + api::Quoted(id));
    return Status::Ok();
  });
  if (!done.ok()) return done;
  ForgetLocked(id, bytes);
  return expired ? ExpiredSession(id) : Status::Ok();
}

Result<std::vector<SessionSnapshot>> SqliteSessionStore::List(const std::string& tenant,
                                                              const std::string& after, int limit,
                                                              std::string* next) {
  next->clear();
  std::vector<Row> rows;
  bool more = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const std::int64_t now = Now();
    SweepLocked(now);
    Stmt q(db_,
           "SELECT id FROM sessions WHERE tenant = ? AND id > ? AND expires_ms > ? "
           "ORDER BY id LIMIT ?");
    q.Text(1, tenant).Text(2, after).Int(3, now).Int(4, std::int64_t(limit) + 1);
    std::vector<std::string> ids;
    int rc;
    while ((rc = q.Step()) == SQLITE_ROW) ids.push_back(q.ColBytes(0));
    if (rc != SQLITE_DONE) return Error(rc, "cannot list the sessions");
    more = int(ids.size()) > limit;
    if (more) ids.pop_back();
    for (const std::string& id : ids) {
      Result<Row> row = ReadLiveLocked(tenant, id, now);
      if (!row.ok()) return row.status();
      rows.push_back(std::move(row).value());
    }
  }
  std::vector<SessionSnapshot> out;
  for (const Row& row : rows) {
    Result<SessionSnapshot> s = Load(row);
    if (!s.ok()) return s.status();
    out.push_back(std::move(s).value());
  }
  if (more && !out.empty()) *next = out.back().id;
  return out;
}

int SqliteSessionStore::SweepLocked(std::int64_t now) {
  std::vector<std::pair<std::string, std::int64_t>> dead;
  Status swept = DeleteOnFullDiskLocked([&]() -> Status {
    dead.clear();
    SqliteTx tx(db_);
    if (tx.begin_rc() != SQLITE_OK) return Error(tx.begin_rc(), "cannot start the sweep");
    {
      Stmt q(db_, "SELECT id, map_bytes FROM sessions WHERE expires_ms <= ?");
      q.Int(1, now);
      int rc;
      while ((rc = q.Step()) == SQLITE_ROW) dead.emplace_back(q.ColBytes(0), q.ColInt(1));
      if (rc != SQLITE_DONE) return Error(rc, "cannot find the expired sessions");
    }
    if (dead.empty()) return Status::Ok();
    for (const auto& d : dead)
      if (Status s = DeleteLocked(d.first); !s.ok()) return s;
    if (int c = tx.Commit(); c != SQLITE_OK) return Error(c, "cannot delete the expired sessions");
    return Status::Ok();
  });
  if (!swept.ok()) return 0;
  for (const auto& [id, bytes] : dead) ForgetLocked(id, bytes);
  return int(dead.size());
}

int SqliteSessionStore::SweepExpired() {
  std::lock_guard<std::mutex> lock(mu_);
  const int n = SweepLocked(Now());
  MakeReserveLocked();  // After a full disk: back once there is room again.
  return n;
}

Status SqliteSessionStore::Ping() {
  std::lock_guard<std::mutex> lock(mu_);
  return Exec("SELECT 1");
}

int SqliteSessionStore::session_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return count_;
}

std::int64_t SqliteSessionStore::memory_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_bytes_;
}

}  // namespace rescueplan::server
