// Session codec: THE stored form of one session record, shared by the durable stores (SQLite and
// Redis), so a new field of the session is one edit here. A record is two byte strings:
//   head: a version byte, then tenant, label, geometry, TTL, creation time, generation and cell
//         counts: O(hypotheses) bytes, read on every call;
//   maps: a version byte, then per hypothesis its name, weight and its cells bit-packed (one bit
//         per cell, row-major, least significant bit first): read only when a process has not
//         yet decoded this generation of the session.
// The id and the expiry are not in the record: a store keeps them as its key and as access state
// (the expiry moves on every touch without the record being rewritten).
//
// Integers are little-endian, doubles their IEEE-754 bits; decoding checks every length and
// MapSet::Create re-derives the obstacle layers, so a corrupt record is an error, never a crash.
//
// Thread-safety: pure functions on values.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "rescueplan/api/session.h"
#include "rescueplan/core/belief.h"
#include "rescueplan/core/map_set.h"
#include "rescueplan/core/status.h"

namespace rescueplan::server {

struct EncodedSession {
  std::string head;
  std::string maps;               // Empty when the session has no map set.
  std::int64_t map_bytes = 0;     // MapSet::MemoryBytes of the map set (0 when none).
  std::string belief;             // EncodeBelief of the session's belief; empty when none.
  std::int64_t belief_bytes = 0;  // BeliefState::MemoryBytes of it (0 when none).
};

// Everything of `s` but id and expires_unix_ms.
EncodedSession EncodeSession(const api::SessionSnapshot& s);

// Fills every field of *out that the head holds (all but id, maps and expires_unix_ms; counts is
// set only when the session has a map set). kInternal when the head is corrupt or of a version
// this build does not know.
Status DecodeSessionHead(std::string_view head, api::SessionSnapshot* out);

// The map set of a record whose head decoded to `geometry`. kInternal when corrupt.
Result<std::shared_ptr<const MapSet>> DecodeMapSet(std::string_view maps,
                                                   const api::SessionGeometry& geometry);

// A mission belief (core/belief.h) over a session's map set: a version byte, the mismatch factor
// eps and the known overlay packed 2 bits per cell (0 unknown, 1 free, 2 blocked). The posterior
// counts are not stored: decoding replays the known cells onto `prior`, which gives the same
// overlay, counts and weights (Belief::generation() restarts; the session's belief generation is
// the store's to keep). kInternal when corrupt or of another grid size.
std::string EncodeBelief(const Belief& belief);
Result<Belief> DecodeBelief(std::string_view data, std::shared_ptr<const MapSet> prior);
// The session's belief state from EncodeBelief's bytes over `maps` (map set generation
// `map_generation`): the belief and its count of known blocked cells.
Result<std::shared_ptr<const api::BeliefState>> DecodeBeliefState(
    std::string_view data, std::shared_ptr<const MapSet> maps, std::uint64_t map_generation);

}  // namespace rescueplan::server
