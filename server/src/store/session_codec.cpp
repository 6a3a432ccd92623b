// The stored form of a session record (see session_codec.h).
#include "rescueplan/server/store/session_codec.h"

#include <bit>
#include <cstring>

namespace rescueplan::server {
namespace {

// Version 2 added the mismatch factor and the belief generation (version 1 heads still read,
// with the default factor and belief generation = generation).
constexpr std::uint8_t kHeadVersion = 2;
constexpr std::uint8_t kMapsVersion = 1;
constexpr std::uint8_t kBeliefVersion = 1;

class Writer {
 public:
  void U8(std::uint8_t v) { out_.push_back(char(v)); }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) U8(std::uint8_t(v >> (8 * i)));
  }
  void U64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) U8(std::uint8_t(v >> (8 * i)));
  }
  void I64(std::int64_t v) { U64(std::uint64_t(v)); }
  void F64(double v) { U64(std::bit_cast<std::uint64_t>(v)); }
  void Str(const std::string& s) {
    U32(std::uint32_t(s.size()));
    out_.append(s);
  }
  void Bytes(const std::string& s) { out_.append(s); }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

// Reads what Writer wrote; every read checks the length first and a failed read sticks.
class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  bool ok() const { return ok_; }
  bool AtEnd() const { return pos_ == in_.size(); }
  std::uint8_t U8() { return Need(1) ? std::uint8_t(in_[pos_++]) : 0; }
  std::uint32_t U32() {
    std::uint32_t v = 0;
    if (Need(4))
      for (int i = 0; i < 4; ++i) v |= std::uint32_t(std::uint8_t(in_[pos_++])) << (8 * i);
    return v;
  }
  std::uint64_t U64() {
    std::uint64_t v = 0;
    if (Need(8))
      for (int i = 0; i < 8; ++i) v |= std::uint64_t(std::uint8_t(in_[pos_++])) << (8 * i);
    return v;
  }
  std::int64_t I64() { return std::int64_t(U64()); }
  double F64() { return std::bit_cast<double>(U64()); }
  std::string Str() {
    const std::uint32_t n = U32();
    if (!Need(n)) return {};
    std::string s(in_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  std::string_view Bytes(std::size_t n) {
    if (!Need(n)) return {};
    std::string_view s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }

 private:
  bool Need(std::size_t n) {
    if (!ok_ || in_.size() - pos_ < n) ok_ = false;
    return ok_;
  }
  std::string_view in_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

Status Corrupt(const std::string& what) {
  return Status::Internal("a stored session record is corrupt: " + what);
}

std::string PackBits(const Grid& grid) {
  const std::vector<std::uint8_t>& cells = grid.data();
  std::string out((cells.size() + 7) / 8, '\0');
  for (std::size_t i = 0; i < cells.size(); ++i)
    if (cells[i]) out[i >> 3] = char(std::uint8_t(out[i >> 3]) | (1u << (i & 7)));
  return out;
}

void UnpackBits(std::string_view bits, Grid* grid) {
  std::vector<std::uint8_t>& cells = grid->data();
  for (std::size_t i = 0; i < cells.size(); ++i)
    cells[i] = (std::uint8_t(bits[i >> 3]) >> (i & 7)) & 1u;
}

void EncodeHead(const api::SessionSnapshot& s, Writer* w) {
  w->U8(kHeadVersion);
  w->Str(s.tenant);
  w->Str(s.label);
  w->U32(std::uint32_t(s.geometry.rows));
  w->U32(std::uint32_t(s.geometry.cols));
  w->F64(s.geometry.resolution);
  w->F64(s.geometry.origin_x);
  w->F64(s.geometry.origin_y);
  w->I64(s.ttl_s);
  w->I64(s.created_unix_ms);
  w->U64(s.generation);
  w->F64(s.mismatch_factor);
  w->U64(s.belief_generation);
  const bool has_maps = s.maps != nullptr;
  w->U8(has_maps ? 1 : 0);
  if (!has_maps) return;
  const api::CellCounts counts = s.counts ? *s.counts : api::CountCells(*s.maps);
  w->I64(counts.fixed_cells);
  w->I64(counts.random_cells);
  w->U32(std::uint32_t(counts.blocked_cells.size()));
  for (std::int64_t b : counts.blocked_cells) w->I64(b);
}

std::string EncodeMaps(const MapSet& maps) {
  Writer w;
  w.U8(kMapsVersion);
  w.U32(std::uint32_t(maps.size()));
  for (const Hypothesis& h : maps.hypotheses()) {
    w.Str(h.name);
    w.F64(h.weight);
    w.Bytes(PackBits(h.grid));
  }
  return w.Take();
}

}  // namespace

EncodedSession EncodeSession(const api::SessionSnapshot& s) {
  EncodedSession out;
  Writer head;
  EncodeHead(s, &head);
  out.head = head.Take();
  if (s.maps) {
    out.maps = EncodeMaps(*s.maps);
    out.map_bytes = std::int64_t(s.maps->MemoryBytes());
  }
  if (s.maps && s.belief) {
    out.belief = EncodeBelief(s.belief->belief);
    out.belief_bytes = s.belief->MemoryBytes();
  }
  return out;
}

Status DecodeSessionHead(std::string_view head, api::SessionSnapshot* out) {
  Reader r(head);
  const std::uint8_t version = r.U8();
  if (r.ok() && version != kHeadVersion && version != 1)
    return Corrupt("head version " + std::to_string(version) + " is not known to this build (" +
                   std::to_string(kHeadVersion) + ")");
  out->tenant = r.Str();
  out->label = r.Str();
  out->geometry.rows = int(r.U32());
  out->geometry.cols = int(r.U32());
  out->geometry.resolution = r.F64();
  out->geometry.origin_x = r.F64();
  out->geometry.origin_y = r.F64();
  out->ttl_s = r.I64();
  out->created_unix_ms = r.I64();
  out->generation = r.U64();
  out->mismatch_factor = version >= 2 ? r.F64() : kDefaultMismatchFactor;
  out->belief_generation = version >= 2 ? r.U64() : out->generation;
  out->belief = nullptr;
  out->counts = nullptr;
  if (r.U8() == 1) {
    auto counts = std::make_shared<api::CellCounts>();
    counts->fixed_cells = r.I64();
    counts->random_cells = r.I64();
    const std::uint32_t n = r.U32();
    if (n > std::uint32_t(kMaxHypotheses))
      return Corrupt("head lists " + std::to_string(n) + " hypotheses");
    for (std::uint32_t i = 0; i < n && r.ok(); ++i) counts->blocked_cells.push_back(r.I64());
    out->counts = std::move(counts);
  }
  if (!r.ok()) return Corrupt("the head is truncated");
  if (!r.AtEnd()) return Corrupt("the head has trailing bytes");
  if (out->geometry.rows < 1 || out->geometry.cols < 1) return Corrupt("the head's grid is empty");
  return Status::Ok();
}

Result<std::shared_ptr<const MapSet>> DecodeMapSet(std::string_view maps,
                                                   const api::SessionGeometry& geometry) {
  Reader r(maps);
  const std::uint8_t version = r.U8();
  if (r.ok() && version != kMapsVersion)
    return Corrupt("map set version " + std::to_string(version) + " is not known to this build");
  const std::uint32_t n = r.U32();
  if (!r.ok() || n < 1 || n > std::uint32_t(kMaxHypotheses))
    return Corrupt("the map set has " + std::to_string(n) + " hypotheses");
  MapSetInput in;
  CopyGeometry(geometry, &in);
  const std::size_t cells = std::size_t(geometry.rows) * std::size_t(geometry.cols);
  in.hypotheses.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    Hypothesis h;
    h.name = r.Str();
    h.weight = r.F64();
    std::string_view bits = r.Bytes((cells + 7) / 8);
    if (!r.ok()) return Corrupt("the map set is truncated in hypothesis " + std::to_string(i));
    h.grid = Grid(geometry.rows, geometry.cols);
    UnpackBits(bits, &h.grid);
    in.hypotheses.push_back(std::move(h));
  }
  if (!r.AtEnd()) return Corrupt("the map set has trailing bytes");
  Result<MapSet> set = MapSet::Create(std::move(in));
  if (!set.ok()) return Corrupt("the map set does not validate: " + set.status().message());
  return std::shared_ptr<const MapSet>(std::make_shared<const MapSet>(std::move(set).value()));
}

std::string EncodeBelief(const Belief& belief) {
  Writer w;
  w.U8(kBeliefVersion);
  w.F64(belief.mismatch_factor());
  const std::vector<std::int8_t>& overlay = belief.overlay();
  w.U64(overlay.size());
  std::string packed((overlay.size() + 3) / 4, '\0');
  for (std::size_t i = 0; i < overlay.size(); ++i) {
    const unsigned code = overlay[i] < 0 ? 0u : overlay[i] == 0 ? 1u : 2u;
    packed[i >> 2] = char(std::uint8_t(packed[i >> 2]) | (code << (2 * (i & 3))));
  }
  w.Bytes(packed);
  return w.Take();
}

Result<Belief> DecodeBelief(std::string_view data, std::shared_ptr<const MapSet> prior) {
  if (!prior) return Corrupt("a belief without its map set");
  Reader r(data);
  const std::uint8_t version = r.U8();
  if (r.ok() && version != kBeliefVersion)
    return Corrupt("belief version " + std::to_string(version) + " is not known to this build");
  const double eps = r.F64();
  const std::uint64_t cells = r.U64();
  if (!r.ok() || cells != prior->cells())
    return Corrupt("the belief covers " + std::to_string(cells) + " cells, its map set " +
                   std::to_string(prior->cells()));
  std::string_view packed = r.Bytes((cells + 3) / 4);
  if (!r.ok()) return Corrupt("the belief is truncated");
  if (!r.AtEnd()) return Corrupt("the belief has trailing bytes");
  Observation known;
  const int cols = prior->cols();
  for (std::size_t i = 0; i < cells; ++i) {
    const unsigned code = (std::uint8_t(packed[i >> 2]) >> (2 * (i & 3))) & 3u;
    if (code == 3) return Corrupt("the belief has a bad cell value");
    const Cell c{int(i) / cols, int(i) % cols};
    if (code == 1) known.free_cells.push_back(c);
    if (code == 2) known.blocked_cells.push_back(c);
  }
  Result<Belief> belief = Belief::Create(std::move(prior), eps);
  if (!belief.ok()) return Corrupt("the belief does not validate: " + belief.status().message());
  if (Result<ObserveResult> o = belief->Observe(known); !o.ok())
    return Corrupt("the belief does not replay: " + o.status().message());
  return belief;
}

Result<std::shared_ptr<const api::BeliefState>> DecodeBeliefState(
    std::string_view data, std::shared_ptr<const MapSet> maps, std::uint64_t map_generation) {
  Result<Belief> belief = DecodeBelief(data, std::move(maps));
  if (!belief.ok()) return belief.status();
  auto state = std::make_shared<api::BeliefState>();
  state->map_generation = map_generation;
  for (std::int8_t v : belief->overlay()) state->known_blocked += v > 0;
  state->belief = std::move(belief).value();
  return std::shared_ptr<const api::BeliefState>(std::move(state));
}

}  // namespace rescueplan::server
