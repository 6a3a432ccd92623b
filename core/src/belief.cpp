#include "rescueplan/core/belief.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "rescueplan/core/cell_text.h"

namespace rescueplan {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

Status CheckEps(double eps) {
  if (!std::isfinite(eps) || eps < 0 || eps >= 1)
    return Status::InvalidArgument("mismatch factor must be finite and in [0, 1), got " +
                                   std::to_string(eps));
  return Status::Ok();
}

// One observed (cell index, value) pair.
struct Observed {
  CellIndex index;
  std::int8_t value;
};

// `list` and `k` name the input entry, e.g. "free_cells[3]", built only on error.
Status CheckInside(const MapSet& maps, Cell c, const char* list, std::size_t k) {
  if (c.row < 0 || c.col < 0 || c.row >= maps.rows() || c.col >= maps.cols())
    return Status::InvalidArgument(std::string(list) + "[" + std::to_string(k) + "] cell " +
                                   FormatCell(c) + " is outside the " +
                                   std::to_string(maps.rows()) + " x " +
                                   std::to_string(maps.cols()) + " grid");
  return Status::Ok();
}

// Phase 1 of Observe: every input cell inside, every patch value known, in input order.
Status Collect(const MapSet& maps, const Observation& obs, std::vector<Observed>* out) {
  const int cols = maps.cols();
  for (std::size_t k = 0; k < obs.free_cells.size(); ++k) {
    const Cell c = obs.free_cells[k];
    if (Status s = CheckInside(maps, c, "free_cells", k); !s.ok()) return s;
    out->push_back({c.row * cols + c.col, 0});
  }
  for (std::size_t k = 0; k < obs.blocked_cells.size(); ++k) {
    const Cell c = obs.blocked_cells[k];
    if (Status s = CheckInside(maps, c, "blocked_cells", k); !s.ok()) return s;
    out->push_back({c.row * cols + c.col, 1});
  }
  for (std::size_t p = 0; p < obs.patches.size(); ++p) {
    const ObservedPatch& patch = obs.patches[p];
    for (std::size_t j = 0; j < patch.rows.size(); ++j) {
      for (std::size_t k = 0; k < patch.rows[j].size(); ++k) {
        const std::int8_t v = patch.rows[j][k];
        if (v == -1) continue;
        // 64-bit so a huge top-left or patch cannot overflow before the inside check.
        const long long r = (long long)patch.top_left.row + (long long)j;
        const long long c = (long long)patch.top_left.col + (long long)k;
        const bool inside = r >= 0 && c >= 0 && r < maps.rows() && c < maps.cols();
        if ((v != 0 && v != 1) || !inside) {
          const std::string where = "patches[" + std::to_string(p) + "] row " + std::to_string(j) +
                                    " value " + std::to_string(k) + " (cell " + FormatCell(r, c) +
                                    ")";
          if (v != 0 && v != 1)
            return Status::InvalidArgument(where + " is " + std::to_string(int(v)) +
                                           "; values are 0 free, 1 blocked, -1 not observed");
          return Status::InvalidArgument(where + " is outside the " + std::to_string(maps.rows()) +
                                         " x " + std::to_string(maps.cols()) + " grid");
        }
        out->push_back({int(r) * cols + int(c), v});
      }
    }
  }
  return Status::Ok();
}

// Phase 2 of Observe: sort, reject contradictions (lowest index first), drop duplicates.
Status Deduplicate(const MapSet& maps, std::vector<Observed>* cells) {
  std::sort(cells->begin(), cells->end(), [](const Observed& a, const Observed& b) {
    return a.index != b.index ? a.index < b.index : a.value < b.value;
  });
  std::size_t out = 0;
  for (std::size_t k = 0; k < cells->size(); ++k) {
    const Observed o = (*cells)[k];
    if (out > 0 && (*cells)[out - 1].index == o.index) {
      if ((*cells)[out - 1].value != o.value)
        return Status::InvalidArgument(
            "cell " + FormatCell(Cell{o.index / maps.cols(), o.index % maps.cols()}) +
            " is observed both free and blocked in one observation");
      continue;
    }
    (*cells)[out++] = o;
  }
  cells->resize(out);
  return Status::Ok();
}

}  // namespace

Result<Belief> Belief::Create(std::shared_ptr<const MapSet> prior, double mismatch_factor) {
  if (!prior) return Status::InvalidArgument("belief needs a map set");
  if (Status s = CheckEps(mismatch_factor); !s.ok()) return s;
  Belief b;
  b.prior_ = std::move(prior);
  b.eps_ = mismatch_factor;
  b.overlay_.assign(b.prior_->cells(), std::int8_t(CellKnowledge::kUnknown));
  b.wrong_.assign(b.prior_->size(), 0);
  b.right_.assign(b.prior_->size(), 0);
  return b;
}

// Adds (sign = +1) or removes (sign = -1) the contribution of `value` observed at `index` to every
// hypothesis' counts: the hypotheses whose own value equals it got it right.
void Belief::Count(CellIndex index, std::int8_t value, int sign) {
  const std::uint64_t blocked = prior_->blocked_mask()[index];
  const std::uint64_t agree = value == 1 ? blocked : (~blocked & prior_->all_mask());
  for (int i = 0; i < prior_->size(); ++i) {
    if ((agree >> i) & 1u) {
      right_[i] += sign;
    } else {
      wrong_[i] += sign;
    }
  }
}

Result<ObserveResult> Belief::Observe(const Observation& observation) {
  std::vector<Observed> cells;
  if (Status s = Collect(*prior_, observation, &cells); !s.ok()) return s;
  if (Status s = Deduplicate(*prior_, &cells); !s.ok()) return s;
  // Validated: from here on nothing can fail.
  ObserveResult result;
  result.observed_cells = int(cells.size());
  for (const Observed& o : cells) {
    const std::int8_t before = overlay_[o.index];
    if (before == o.value) continue;
    if (before == std::int8_t(CellKnowledge::kUnknown)) {
      ++known_cells_;
    } else {
      Count(o.index, before, -1);
    }
    Count(o.index, o.value, +1);
    overlay_[o.index] = o.value;
    result.changes.push_back({o.index, CellKnowledge(before), CellKnowledge(o.value)});
  }
  if (!result.changes.empty()) ++generation_;
  result.generation = generation_;
  return result;
}

void Belief::Reset() {
  std::fill(overlay_.begin(), overlay_.end(), std::int8_t(CellKnowledge::kUnknown));
  std::fill(wrong_.begin(), wrong_.end(), 0);
  std::fill(right_.begin(), right_.end(), 0);
  known_cells_ = 0;
  ++generation_;
}

Status Belief::SetMismatchFactor(double eps) {
  if (Status s = CheckEps(eps); !s.ok()) return s;
  if (eps != eps_) {
    eps_ = eps;
    ++generation_;
  }
  return Status::Ok();
}

// Log-space posterior. N <= 64 values: plain loops; Eigen would add nothing for vectors this
// short and the terms need per-element special cases (0 * ln 0 = 0 for a hypothesis with no
// wrong cell under eps = 0).
BeliefSnapshot Belief::Snapshot() const {
  BeliefSnapshot snap;
  const int n = prior_->size();
  snap.hypotheses.resize(n);
  snap.known_cells = known_cells_;
  snap.generation = generation_;
  snap.mismatch_factor = eps_;
  const double log_eps = eps_ > 0 ? std::log(eps_) : kNegInf;
  const double log_keep = std::log1p(-eps_);
  double best = kNegInf;
  for (int i = 0; i < n; ++i) {
    HypothesisBelief& h = snap.hypotheses[i];
    h.wrong = wrong_[i];
    h.right = right_[i];
    h.consistent = wrong_[i] == 0;
    double lw = std::log(prior_->weight(i)) + double(right_[i]) * log_keep;
    if (wrong_[i] > 0) lw += double(wrong_[i]) * log_eps;  // -inf when eps = 0
    h.log_weight = lw;
    best = std::max(best, lw);
  }
  snap.usable = best > kNegInf;
  if (!snap.usable) {
    for (HypothesisBelief& h : snap.hypotheses) h.negligible = true;
    return snap;
  }
  double sum = 0;
  for (HypothesisBelief& h : snap.hypotheses) {
    h.weight = std::exp(h.log_weight - best);  // 1 for the best, never all underflowing
    sum += h.weight;
  }
  for (HypothesisBelief& h : snap.hypotheses) {
    h.negligible = !(h.weight >= kNegligibleRelativeWeight);  // relative to the best (= 1)
    h.weight /= sum;
  }
  return snap;
}

std::vector<double> Belief::PosteriorWeights() const {
  const BeliefSnapshot snap = Snapshot();
  std::vector<double> w;
  w.reserve(snap.hypotheses.size());
  for (const HypothesisBelief& h : snap.hypotheses) w.push_back(h.weight);
  return w;
}

Grid KnownWorld(const Belief& belief, bool prior_fixed_known) {
  const MapSet& maps = belief.prior();
  Grid g(maps.rows(), maps.cols());
  const std::vector<std::int8_t>& overlay = belief.overlay();
  for (std::size_t c = 0; c < overlay.size(); ++c) {
    const std::int8_t v = overlay[c];
    const bool blocked = v == std::int8_t(CellKnowledge::kUnknown)
                             ? prior_fixed_known && maps.fixed().Blocked(int(c))
                             : v == std::int8_t(CellKnowledge::kBlocked);
    g.SetBlocked(int(c), blocked);
  }
  return g;
}

}  // namespace rescueplan
