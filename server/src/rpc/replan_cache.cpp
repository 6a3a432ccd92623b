// The fast-replanning cache (see replan_cache.h).
#include "rescueplan/server/rpc/replan_cache.h"

namespace rescueplan::server {

const BeliefFields* ReplanCache::Lease::fields() const {
  return entry_ ? &entry_->fields : nullptr;
}

ReplanCache::ReplanCache(MemoryBudget* budget, int max_entries)
    : budget_(budget), max_entries_(max_entries) {}

std::int64_t ReplanCache::EntryBytes(const MapSet& maps) {
  const std::int64_t cells = std::int64_t(maps.cells());
  const std::int64_t per_hypothesis =
      cells * std::int64_t(sizeof(std::uint8_t) + sizeof(StepCount) + sizeof(double));
  // + the followed overlay, + the effective map set the fields keep for warm plans.
  return per_hypothesis * maps.size() + cells + BeliefFields::EffectiveMapSetBytes(maps);
}

void ReplanCache::EraseLocked(const Key& key) {
  auto it = entries_.find(key);
  if (it == entries_.end()) return;
  lru_.erase(it->second->lru);
  entries_.erase(it);  // A lease still holding the entry keeps it (and its bytes) until it ends.
}

Result<Reservation> ReplanCache::MakeRoomLocked(std::int64_t bytes, const std::string& session) {
  while (!lru_.empty() && int(entries_.size()) >= max_entries_) {
    EraseLocked(lru_.back());
    ++stats_.evictions;
  }
  const std::string what = "the replanning cache entry of session '" + session + "'";
  for (;;) {
    Result<Reservation> r = budget_->Reserve(bytes, what);
    if (r.ok() || lru_.empty()) return r;
    EraseLocked(lru_.back());
    ++stats_.evictions;
  }
}

Status ReplanCache::Follow(Entry& e, std::uint64_t belief_generation, const Belief& belief,
                           const StopCheck& stop, bool* repaired) {
  *repaired = false;
  if (e.belief_generation == belief_generation) return Status::Ok();
  const std::vector<std::int8_t>& now = belief.overlay();
  std::vector<CellChange> changes;
  for (std::size_t c = 0; c < now.size(); ++c) {
    if (now[c] == e.overlay[c]) continue;
    changes.push_back({int(c), CellKnowledge(e.overlay[c]), CellKnowledge(now[c])});
  }
  if (!changes.empty()) {
    *repaired = true;
    if (Status s = e.fields.Update(belief, changes, stop); !s.ok()) return s;
    for (const CellChange& ch : changes) e.overlay[std::size_t(ch.index)] = std::int8_t(ch.after);
  }
  e.belief_generation = belief_generation;
  return Status::Ok();
}

Result<ReplanCache::Lease> ReplanCache::Acquire(
    const std::string& session, std::uint64_t map_generation, std::uint64_t belief_generation,
    const Belief& belief, Cell goal, const SearchOptions& options, const StopCheck& stop) {
  Lease lease;
  if (max_entries_ <= 0) return lease;
  const Key key{session, map_generation, goal.row * belief.prior().cols() + goal.col,
                int(options.connectivity), options.allow_corner_cutting};
  std::shared_ptr<Entry> entry;
  bool fresh = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(key);
    if (it != entries_.end()) {
      entry = it->second;
      lru_.splice(lru_.begin(), lru_, entry->lru);
      ++stats_.hits;
    } else {
      Result<Reservation> room = MakeRoomLocked(EntryBytes(belief.prior()), session);
      if (!room.ok()) {
        ++stats_.refused;
        return lease;
      }
      entry = std::make_shared<Entry>();
      entry->key = key;
      entry->reservation = std::move(room).value();
      lru_.push_front(key);
      entry->lru = lru_.begin();
      entries_.emplace(key, entry);
      fresh = true;
      ++stats_.misses;
      // Locked before it is visible unlocked: others wait for it to be built.
      lease.lock_ = std::unique_lock<std::mutex>(entry->mu);
    }
  }
  if (!fresh) lease.lock_ = std::unique_lock<std::mutex>(entry->mu);
  Status s;
  if (entry->valid) {
    bool repaired = false;
    s = Follow(*entry, belief_generation, belief, stop, &repaired);
    if (s.ok() && repaired) {
      std::lock_guard<std::mutex> lock(mu_);
      ++stats_.repairs;
    }
    lease.cached_ = true;
  } else {
    Result<BeliefFields> built = BeliefFields::Create(belief, goal, options, stop);
    if (built.ok()) {
      entry->fields = std::move(built).value();
      entry->overlay = belief.overlay();
      entry->belief_generation = belief_generation;
      entry->valid = true;
    }
    s = built.status();
  }
  if (!s.ok()) {
    entry->valid = false;  // Half-repaired or never built: nobody may use it.
    lease.lock_.unlock();
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(key);
    if (it != entries_.end() && it->second == entry) EraseLocked(key);
    return s;
  }
  lease.entry_ = std::move(entry);
  return lease;
}

void ReplanCache::DropSession(const std::string& session) {
  std::lock_guard<std::mutex> lock(mu_);
  for (auto it = entries_.begin(); it != entries_.end();) {
    auto next = std::next(it);
    if (std::get<0>(it->first) == session) EraseLocked(it->first);
    it = next;
  }
}

int ReplanCache::entries() const {
  std::lock_guard<std::mutex> lock(mu_);
  return int(entries_.size());
}

std::int64_t ReplanCache::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::int64_t n = 0;
  for (const auto& [key, e] : entries_) n += e->reservation.bytes();
  return n;
}

ReplanCache::Stats ReplanCache::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace rescueplan::server
