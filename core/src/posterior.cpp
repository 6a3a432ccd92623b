// The posterior of a prior model given observed cells (posterior.h, algorithms.md §10.14).
//
// Exact components are enumerated over their 2^n presence states x = a | b << n_lo (a the low
// half, b the high half of the obstacles). A state is infeasible when it misses a clause C,
// i.e. x is a subset of ~C: the infeasible set is the down-closure of the masks ~C, one
// sum-over-subsets pass (n 2^n steps, independent of the number of clauses). The log prior of
// x is l_lo(a) + l_hi(b); the feasible weights exp(l - max) are formed column by column (one b
// at a time, an Eigen array of 2^n_lo), their row sums r and column sums s kept, and the
// marginals are bit matrices times those sums (Eigen): P(j) = B_lo^T r / Z (low j) or
// B_hi^T s / Z (high j). Draws pick b by s and then a by the recomputed column b.
#include "rescueplan/core/posterior.h"

#include <Eigen/Dense>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#include "rescueplan/core/rng.h"

namespace rescueplan {

struct Posterior::Component {
  std::vector<int> obstacles;             // global indices, ascending
  std::vector<std::vector<int>> clauses;  // local indices, each ascending, deduplicated
  std::vector<double> p;                  // local prior probabilities, in (0, 1)
  std::vector<double> marginals;          // local posterior marginals
  double log_evidence = 0;                // ln P(every clause satisfied) under the prior
  bool exact = false;
  // Exact only.
  int n_lo = 0, n_hi = 0;
  std::vector<std::uint64_t> infeasible;  // 2^n flags, 64 per word
  bool Infeasible(std::size_t x) const { return (infeasible[x >> 6] >> (x & 63)) & 1; }
  Eigen::ArrayXd l_lo, l_hi;  // log prior of each half
  double max_log = 0;         // largest feasible l_lo(a) + l_hi(b)
  Eigen::ArrayXd column_sum;  // s(b)
  double total = 0;           // sum of s
  // Sampled only: CSR obstacle -> clauses containing it, and clauses whose last member it is.
  std::vector<std::size_t> of_begin, last_begin;
  std::vector<int> of_clause, last_clause;

  std::size_t Bytes() const {
    std::size_t b = sizeof(*this) + 8 * infeasible.size() +
                    8 * std::size_t(l_lo.size() + l_hi.size() + column_sum.size());
    for (const auto& c : clauses) b += c.size() * sizeof(int) + sizeof(c);
    b += (obstacles.size() + of_clause.size() + last_clause.size()) * sizeof(int);
    b += (p.size() + marginals.size() + of_begin.size() + last_begin.size()) * 8;
    return b;
  }
};

namespace {

using Component = Posterior::Component;
constexpr double kNegInf = -std::numeric_limits<double>::infinity();

enum : std::uint8_t { kFree = 0, kPresent = 1, kAbsent = 2, kInComponent = 3 };

Status ValidateOptions(const PosteriorOptions& o) {
  if (o.max_exact_obstacles < 0 || o.max_exact_obstacles > kMaxExactObstacles)
    return Status::InvalidArgument("max_exact_obstacles must be in 0 .. " +
                                   std::to_string(kMaxExactObstacles) + ", got " +
                                   std::to_string(o.max_exact_obstacles));
  if (o.gibbs_burn_in_sweeps < 0)
    return Status::InvalidArgument("gibbs_burn_in_sweeps must be >= 0");
  if (o.gibbs_thinning_sweeps < 1)
    return Status::InvalidArgument("gibbs_thinning_sweeps must be >= 1");
  if (o.marginal_sweeps < 1) return Status::InvalidArgument("marginal_sweeps must be >= 1");
  if (o.evidence_particles < 1) return Status::InvalidArgument("evidence_particles must be >= 1");
  if (o.max_component_updates < 1)
    return Status::InvalidArgument("max_component_updates must be >= 1");
  return Status::Ok();
}

// The latest observation of each cell, ascending cell index; kInvalidArgument for a cell outside.
Result<std::vector<CellObservation>> Overlay(const PriorModel& model,
                                             std::span<const CellObservation> history) {
  std::vector<std::pair<CellIndex, std::size_t>> order;
  order.reserve(history.size());
  for (std::size_t k = 0; k < history.size(); ++k) {
    const CellIndex c = history[k].cell;
    if (c < 0 || std::size_t(c) >= model.cells())
      return Status::InvalidArgument(
          "history[" + std::to_string(k) + "].cell = " + std::to_string(c) + " is outside the " +
          std::to_string(model.rows()) + " x " + std::to_string(model.cols()) + " grid");
    order.emplace_back(c, k);
  }
  std::sort(order.begin(), order.end());
  std::vector<CellObservation> out;
  for (std::size_t k = 0; k < order.size(); ++k)
    if (k + 1 == order.size() || order[k + 1].first != order[k].first)
      out.push_back(history[order[k].second]);
  return out;
}

// Exact enumeration of one component (file comment).
void EnumerateExact(Component& c) {
  const int n = int(c.obstacles.size());
  c.exact = true;
  c.n_lo = (n + 1) / 2;
  c.n_hi = n - c.n_lo;
  const std::uint32_t full = (1u << n) - 1;  // n <= kMaxExactObstacles
  const std::size_t S = std::size_t(1) << n, L = std::size_t(1) << c.n_lo,
                    H = std::size_t(1) << c.n_hi;
  const std::size_t W = (S + 63) / 64;
  c.infeasible.assign(W, 0);
  for (const std::vector<int>& clause : c.clauses) {
    std::uint32_t m = 0;
    for (int j : clause) m |= 1u << j;
    const std::uint32_t x = ~m & full;
    c.infeasible[x >> 6] |= std::uint64_t(1) << (x & 63);
  }
  // Down-closure: a state with bit i clear takes the flag of the state with bit i set. Bits
  // 0..5 are inside a word (mask: the positions whose bit i is clear), higher bits across words.
  static constexpr std::uint64_t kClear[6] = {0x5555555555555555ULL, 0x3333333333333333ULL,
                                              0x0F0F0F0F0F0F0F0FULL, 0x00FF00FF00FF00FFULL,
                                              0x0000FFFF0000FFFFULL, 0x00000000FFFFFFFFULL};
  for (int i = 0; i < std::min(n, 6); ++i)
    for (std::uint64_t& w : c.infeasible) w |= (w >> (1u << i)) & kClear[i];
  for (int i = 6; i < n; ++i)
    for (std::size_t w = 0; w < W; ++w)
      if (!((w >> (i - 6)) & 1)) c.infeasible[w] |= c.infeasible[w | (std::size_t(1) << (i - 6))];
  auto half = [&](int first, int count, Eigen::ArrayXd* l) {
    l->resize(Eigen::Index(1) << count);
    double base = 0;
    for (int j = first; j < first + count; ++j) base += std::log1p(-c.p[j]);
    (*l)(0) = base;
    for (Eigen::Index a = 1; a < l->size(); ++a) {
      const int k = std::countr_zero(std::uint64_t(a));
      const double logit = std::log(c.p[first + k]) - std::log1p(-c.p[first + k]);
      (*l)(a) = (*l)(a & (a - 1)) + logit;
    }
  };
  half(0, c.n_lo, &c.l_lo);
  half(c.n_lo, c.n_hi, &c.l_hi);
  c.max_log = kNegInf;
  for (std::size_t x = 0; x < S; ++x)
    if (!c.Infeasible(x))
      c.max_log = std::max(c.max_log,
                           c.l_lo(Eigen::Index(x & (L - 1))) + c.l_hi(Eigen::Index(x >> c.n_lo)));
  Eigen::ArrayXd row_sum = Eigen::ArrayXd::Zero(Eigen::Index(L));
  c.column_sum.resize(Eigen::Index(H));
  for (std::size_t b = 0; b < H; ++b) {
    Eigen::ArrayXd col = (c.l_lo + (c.l_hi(Eigen::Index(b)) - c.max_log)).exp();
    for (std::size_t a = 0; a < L; ++a)
      if (c.Infeasible(a | (b << c.n_lo))) col(Eigen::Index(a)) = 0;
    row_sum += col;
    c.column_sum(Eigen::Index(b)) = col.sum();
  }
  c.total = c.column_sum.sum();
  c.log_evidence = c.max_log + std::log(c.total);
  // Marginals: bit matrices (state x obstacle) times the sums.
  auto bits = [](int count) {
    Eigen::MatrixXd B(Eigen::Index(1) << count, count);
    for (Eigen::Index a = 0; a < B.rows(); ++a)
      for (int j = 0; j < count; ++j) B(a, j) = double((a >> j) & 1);
    return B;
  };
  const Eigen::VectorXd m_lo = bits(c.n_lo).transpose() * row_sum.matrix() / c.total;
  const Eigen::VectorXd m_hi = bits(c.n_hi).transpose() * c.column_sum.matrix() / c.total;
  c.marginals.resize(n);
  for (int j = 0; j < c.n_lo; ++j) c.marginals[j] = m_lo(j);
  for (int j = 0; j < c.n_hi; ++j) c.marginals[c.n_lo + j] = m_hi(j);
}

// The index of the first entry of `weights` whose running sum exceeds u (the last positive one
// when rounding leaves u at the end).
std::size_t Pick(const Eigen::ArrayXd& weights, double u) {
  double run = 0;
  std::size_t last = 0;
  for (Eigen::Index k = 0; k < weights.size(); ++k) {
    if (weights(k) <= 0) continue;
    last = std::size_t(k);
    run += weights(k);
    if (u < run) return std::size_t(k);
  }
  return last;
}

std::uint32_t DrawExact(const Component& c, SplitMix64& rng) {
  const std::size_t b = Pick(c.column_sum, rng.Uniform() * c.total);
  Eigen::ArrayXd col = (c.l_lo + (c.l_hi(Eigen::Index(b)) - c.max_log)).exp();
  for (Eigen::Index a = 0; a < col.size(); ++a)
    if (c.Infeasible(std::size_t(a) | (b << c.n_lo))) col(a) = 0;
  const std::size_t a = Pick(col, rng.Uniform() * c.column_sum(Eigen::Index(b)));
  return std::uint32_t(a | (b << c.n_lo));
}

// Builds the sampled component's CSR lists (clauses of each obstacle, clauses ending at it).
void BuildLists(Component& c) {
  const int n = int(c.obstacles.size());
  std::vector<std::vector<int>> of(n), last(n);
  for (int k = 0; k < int(c.clauses.size()); ++k) {
    for (int j : c.clauses[k]) of[j].push_back(k);
    last[c.clauses[k].back()].push_back(k);
  }
  auto flatten = [n](const std::vector<std::vector<int>>& lists, std::vector<std::size_t>* begin,
                     std::vector<int>* flat) {
    for (int j = 0; j < n; ++j) {
      begin->push_back(flat->size());
      flat->insert(flat->end(), lists[j].begin(), lists[j].end());
    }
    begin->push_back(flat->size());
  };
  flatten(of, &c.of_begin, &c.of_clause);
  flatten(last, &c.last_begin, &c.last_clause);
}

// A Gibbs chain over one sampled component, started at all-present (feasible).
class GibbsChain {
 public:
  explicit GibbsChain(const Component& c) : c_(c), x_(c.obstacles.size(), 1) {
    count_.reserve(c.clauses.size());
    for (const auto& clause : c.clauses) count_.push_back(int(clause.size()));
  }
  // One sweep in obstacle order, one uniform per obstacle; adds P(x_j = 1 | rest) to rb[j]
  // when rb is not null.
  void Sweep(SplitMix64& rng, double* rb) {
    for (std::size_t j = 0; j < x_.size(); ++j) {
      bool forced = false;
      if (x_[j])
        for (std::size_t s = c_.of_begin[j]; s < c_.of_begin[j + 1] && !forced; ++s)
          forced = count_[c_.of_clause[s]] == 1;
      const double u = rng.Uniform();
      const std::uint8_t next = forced ? 1 : (u < c_.p[j] ? 1 : 0);
      if (rb != nullptr) rb[j] += forced ? 1.0 : c_.p[j];
      if (next != x_[j]) {
        const int delta = next ? 1 : -1;
        for (std::size_t s = c_.of_begin[j]; s < c_.of_begin[j + 1]; ++s)
          count_[c_.of_clause[s]] += delta;
        x_[j] = next;
      }
    }
  }
  const std::vector<std::uint8_t>& state() const { return x_; }

 private:
  const Component& c_;
  std::vector<std::uint8_t> x_;
  std::vector<int> count_;
};

// Sequential importance sampling of a sampled component's evidence: obstacles in order, each
// drawn from its prior unless it is the last member of a clause still unsatisfied (then present,
// weight times p). The mean weight is an unbiased estimate of P(every clause satisfied).
double EstimateLogEvidence(const Component& c, int particles, SplitMix64& rng) {
  const std::size_t n = c.obstacles.size();
  std::vector<std::uint8_t> sat(c.clauses.size());
  std::vector<double> logw(std::size_t(particles), 0.0);
  for (double& lw : logw) {
    std::fill(sat.begin(), sat.end(), 0);
    for (std::size_t j = 0; j < n; ++j) {
      bool forced = false;
      for (std::size_t s = c.last_begin[j]; s < c.last_begin[j + 1] && !forced; ++s)
        forced = !sat[c.last_clause[s]];
      const double u = rng.Uniform();
      const bool present = forced || u < c.p[j];
      if (forced) lw += std::log(c.p[j]);
      if (present)
        for (std::size_t s = c.of_begin[j]; s < c.of_begin[j + 1]; ++s) sat[c.of_clause[s]] = 1;
    }
  }
  const double mx = *std::max_element(logw.begin(), logw.end());
  double sum = 0;
  for (double lw : logw) sum += std::exp(lw - mx);
  return mx + std::log(sum / double(particles));
}

void SampleComponent(Component& c, const PosteriorOptions& o, SplitMix64& rng) {
  c.exact = false;
  BuildLists(c);
  const std::int64_t cap =
      std::max<std::int64_t>(1, o.max_component_updates / std::int64_t(c.obstacles.size()));
  const int sweeps = int(std::min<std::int64_t>(o.marginal_sweeps, cap));
  const int particles = int(std::min<std::int64_t>(o.evidence_particles, cap));
  GibbsChain chain(c);
  for (int s = 0; s < o.gibbs_burn_in_sweeps; ++s) chain.Sweep(rng, nullptr);
  std::vector<double> rb(c.obstacles.size(), 0.0);
  for (int s = 0; s < sweeps; ++s) chain.Sweep(rng, rb.data());
  c.marginals.resize(rb.size());
  for (std::size_t j = 0; j < rb.size(); ++j) c.marginals[j] = rb[j] / sweeps;
  c.log_evidence = EstimateLogEvidence(c, particles, rng);
}

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Splits the clauses (global obstacle indices, members all kFree) into connected components,
// ordered by their lowest obstacle, with local indices.
std::vector<Component> SplitComponents(const PriorModel& model,
                                       std::vector<std::vector<int>> clauses) {
  for (auto& cl : clauses) std::sort(cl.begin(), cl.end());
  std::sort(clauses.begin(), clauses.end());
  clauses.erase(std::unique(clauses.begin(), clauses.end()), clauses.end());
  std::vector<int> parent(std::size_t(model.obstacle_count()));
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& cl : clauses)
    for (std::size_t k = 1; k < cl.size(); ++k) parent[Find(parent, cl[k])] = Find(parent, cl[0]);
  std::vector<int> members;  // obstacles in some clause, ascending
  for (const auto& cl : clauses) members.insert(members.end(), cl.begin(), cl.end());
  std::sort(members.begin(), members.end());
  members.erase(std::unique(members.begin(), members.end()), members.end());
  std::vector<int> comp_of_root(parent.size(), -1), local(parent.size(), -1);
  std::vector<Component> out;
  for (int j : members) {  // ascending, so components come out by lowest obstacle
    const int r = Find(parent, j);
    if (comp_of_root[r] < 0) {
      comp_of_root[r] = int(out.size());
      out.emplace_back();
    }
    Component& c = out[comp_of_root[r]];
    local[j] = int(c.obstacles.size());
    c.obstacles.push_back(j);
    c.p.push_back(model.probability(j));
  }
  for (const auto& cl : clauses) {
    Component& c = out[comp_of_root[Find(parent, cl[0])]];
    std::vector<int> l;
    for (int j : cl) l.push_back(local[j]);
    c.clauses.push_back(std::move(l));  // ascending: local order follows global order
  }
  return out;
}

}  // namespace

Result<Posterior> Posterior::Create(std::shared_ptr<const PriorModel> model,
                                    std::span<const CellObservation> history,
                                    const PosteriorOptions& options, const StopCheck& stop) {
  const StopCheck& check = OrNeverStop(stop);
  if (model == nullptr) return Status::InvalidArgument("model is null");
  if (Status s = ValidateOptions(options); !s.ok()) return s;
  Result<std::vector<CellObservation>> overlay = Overlay(*model, history);
  if (!overlay.ok()) return overlay.status();
  Posterior post;
  post.model_ = std::move(model);
  post.options_ = options;
  post.observations_ = std::move(*overlay);
  const PriorModel& m = *post.model_;
  const int J = m.obstacle_count();
  post.state_.assign(std::size_t(J), kFree);
  for (int j = 0; j < J; ++j) {
    if (m.probability(j) == 0) post.state_[j] = kAbsent;
    if (m.probability(j) == 1) post.state_[j] = kPresent;
  }
  double log_z = 0;
  auto certain = [&](CellIndex c) {  // blocked in every world of the model
    if (m.IsFixed(c)) return true;
    for (int j : m.Covering(c))
      if (m.probability(j) == 1) return true;
    return false;
  };
  for (const CellObservation& o : post.observations_) {  // free cells first: they factorise
    if (o.blocked) continue;
    if (certain(o.cell)) {
      ++post.unexplained_;
      continue;
    }
    for (int j : m.Covering(o.cell))
      if (post.state_[j] == kFree) {
        post.state_[j] = kAbsent;
        log_z += std::log1p(-m.probability(j));
      }
  }
  std::vector<std::vector<int>> clauses;
  for (const CellObservation& o : post.observations_) {
    if (!o.blocked || certain(o.cell)) continue;
    std::vector<int> cl;
    for (int j : m.Covering(o.cell))
      if (post.state_[j] == kFree) cl.push_back(j);
    if (cl.empty()) ++post.unexplained_;
    else clauses.push_back(std::move(cl));
  }
  for (const auto& cl : clauses)  // unit clauses force their obstacle present
    if (cl.size() == 1 && post.state_[cl[0]] == kFree) {
      post.state_[cl[0]] = kPresent;
      log_z += std::log(m.probability(cl[0]));
    }
  std::erase_if(clauses, [&](const std::vector<int>& cl) {
    return std::any_of(cl.begin(), cl.end(), [&](int j) { return post.state_[j] == kPresent; });
  });
  std::vector<Component> comps = SplitComponents(m, std::move(clauses));
  SplitMix64 rng(options.seed);
  post.marginals_.assign(std::size_t(J), 0.0);
  for (Component& c : comps) {
    if (Status s = check(); !s.ok()) return s;
    const int n = int(c.obstacles.size());
    if (n <= options.max_exact_obstacles) {
      EnumerateExact(c);
      ++post.exact_components_;
    } else {
      SampleComponent(c, options, rng);
      ++post.sampled_components_;
    }
    post.largest_component_ = std::max(post.largest_component_, n);
    log_z += c.log_evidence;
    for (int k = 0; k < n; ++k) {
      post.state_[c.obstacles[k]] = kInComponent;
      post.marginals_[c.obstacles[k]] = c.marginals[k];
    }
    post.components_.push_back(std::make_shared<const Component>(std::move(c)));
  }
  for (int j = 0; j < J; ++j) {
    if (post.state_[j] == kFree) post.marginals_[j] = m.probability(j);
    if (post.state_[j] == kPresent) post.marginals_[j] = 1.0;
  }
  post.log_evidence_ = log_z;
  return post;
}

Result<std::vector<std::vector<std::uint8_t>>> Posterior::DrawPresence(int n,
                                                                       std::uint64_t seed) const {
  if (n < 0) return Status::InvalidArgument("draw count must be >= 0, got " + std::to_string(n));
  const int J = model_->obstacle_count();
  std::vector<std::uint8_t> base(std::size_t(J), 0);
  for (int j = 0; j < J; ++j) base[j] = state_[j] == kPresent ? 1 : 0;
  std::vector<std::vector<std::uint8_t>> out(std::size_t(n), base);
  SplitMix64 rng(seed);
  for (const auto& cp : components_) {
    const Component& c = *cp;
    if (c.exact) {
      for (int d = 0; d < n; ++d) {
        const std::uint32_t x = DrawExact(c, rng);
        for (std::size_t k = 0; k < c.obstacles.size(); ++k) out[d][c.obstacles[k]] = (x >> k) & 1;
      }
      continue;
    }
    GibbsChain chain(c);
    for (int s = 0; s < options_.gibbs_burn_in_sweeps; ++s) chain.Sweep(rng, nullptr);
    for (int d = 0; d < n; ++d) {
      for (int s = 0; s < options_.gibbs_thinning_sweeps; ++s) chain.Sweep(rng, nullptr);
      for (std::size_t k = 0; k < c.obstacles.size(); ++k)
        out[d][c.obstacles[k]] = chain.state()[k];
    }
  }
  for (int d = 0; d < n; ++d)
    for (int j = 0; j < J; ++j)
      if (state_[j] == kFree) out[d][j] = rng.Uniform() < model_->probability(j) ? 1 : 0;
  return out;
}

Grid Posterior::WorldGrid(std::span<const std::uint8_t> present) const {
  Grid g = model_->WorldGrid(present);
  for (const CellObservation& o : observations_) g.SetBlocked(o.cell, o.blocked);
  return g;
}

std::size_t Posterior::MemoryBytes() const {
  std::size_t b = sizeof(*this) + observations_.capacity() * sizeof(CellObservation) +
                  marginals_.capacity() * sizeof(double) + state_.capacity();
  for (const auto& c : components_) b += c->Bytes();
  return b;
}

Result<MixtureWeights> ComputeMixtureWeights(const MapSet& maps, const Posterior& posterior,
                                             double hypotheses_share) {
  if (!std::isfinite(hypotheses_share) || hypotheses_share < 0 || hypotheses_share > 1)
    return Status::InvalidArgument("hypotheses_share must be in [0, 1], got " +
                                   std::to_string(hypotheses_share));
  const PriorModel& m = posterior.model();
  if (maps.rows() != m.rows() || maps.cols() != m.cols())
    return Status::InvalidArgument("the map set is " + std::to_string(maps.rows()) + " x " +
                                   std::to_string(maps.cols()) + ", the model " +
                                   std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
  MixtureWeights w;
  const int K = maps.size();
  std::vector<double> logw(std::size_t(K) + 1, kNegInf);
  for (int i = 0; i < K; ++i) {
    bool ok = true;
    for (const CellObservation& o : posterior.observations())
      if (maps.grid(i).Blocked(o.cell) != o.blocked) {
        ok = false;
        break;
      }
    w.consistent.push_back(ok);
    if (ok && hypotheses_share > 0) logw[i] = std::log(hypotheses_share) + std::log(maps.weight(i));
  }
  if (posterior.unexplained() == 0 && hypotheses_share < 1)
    logw[K] = std::log1p(-hypotheses_share) + posterior.log_evidence();
  const double mx = *std::max_element(logw.begin(), logw.end());
  w.hypothesis.assign(std::size_t(K), 0.0);
  if (mx == kNegInf) {
    w.model = 1.0;
    return w;
  }
  double sum = 0;
  for (double lw : logw) sum += std::exp(lw - mx);
  for (int i = 0; i < K; ++i) w.hypothesis[i] = std::exp(logw[i] - mx) / sum;
  w.model = std::exp(logw[K] - mx) / sum;
  return w;
}

Result<MapSet> BuildMixtureMapSet(const MapSet& maps, const Posterior& posterior,
                                  const MixtureOptions& options) {
  if (options.draws < 0 || options.draws > kMaxHypotheses)
    return Status::InvalidArgument("draws must be in 0 .. " + std::to_string(kMaxHypotheses) +
                                   ", got " + std::to_string(options.draws));
  Result<MixtureWeights> w = ComputeMixtureWeights(maps, posterior, options.hypotheses_share);
  if (!w.ok()) return w.status();
  MapSetInput input = InputLike(maps);
  for (int i = 0; i < maps.size(); ++i)
    if (w->hypothesis[i] > 0) {
      Hypothesis h = maps.hypothesis(i);
      h.weight = w->hypothesis[i];
      input.hypotheses.push_back(std::move(h));
    }
  const int draws = std::min(options.draws, kMaxHypotheses - int(input.hypotheses.size()));
  if (w->model > 0 && draws > 0) {
    Result<std::vector<std::vector<std::uint8_t>>> presence =
        posterior.DrawPresence(draws, options.seed);
    if (!presence.ok()) return presence.status();
    for (int d = 0; d < draws; ++d) {
      Hypothesis h;
      h.name = "draw" + std::to_string(d + 1);
      h.weight = w->model / draws;
      h.grid = posterior.WorldGrid((*presence)[d]);
      input.hypotheses.push_back(std::move(h));
    }
  }
  if (input.hypotheses.empty())
    return Status::FailedPrecondition(
        "no hypothesis agrees with the observations and no draws were requested");
  return MapSet::Create(std::move(input));
}

}  // namespace rescueplan
