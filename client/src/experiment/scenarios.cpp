// Scenario making: the obstacle-level prior generator and the paper look-alike map sets.
//
// Draw order of MakeObstaclePrior (all from one Rng, in this order, so a seed fixes the prior):
//  1. fixed walls, until wall_share * fixed_density of the cells are fixed: per attempt
//     orientation (Bernoulli 0.5: horizontal), length UniformInt(L/6, L/3) with L = min(rows,
//     cols), thickness (Bernoulli 0.3: 2, else 1), row0, col0; then, if the wall was placed,
//     Bernoulli(collapse_share) for a collapsed-wall extension, and if so the end (Bernoulli 0.5:
//     far end), its length UniformInt(3, 6) and its probability;
//  2. fixed blocks, until fixed_density: height UniformInt(1, 3), width UniformInt(1, 3), row0,
//     col0;
//  3. free-standing uncertain obstacles, until uncertain_density of the cells are covered by
//     uncertain cells: kind (Bernoulli 0.5: rubble), size (rubble UniformInt(2, 4) x
//     UniformInt(2, 4); collapsed wall 1 x UniformInt(4, 8), Bernoulli 0.5 for vertical), place
//     (with a corridor: Bernoulli(corridor_share), then t = Uniform01 along the segment and
//     offsets UniformInt(-w, w) for row and col; else row0, col0 uniform), probability.
// Between 2 and 3, collapsed-wall cells that a later fixed wall or block covers are removed.
// A placement touching a keep-free zone is dropped (its draws are spent) and the loop goes on;
// each phase stops after a bounded number of attempts.
#include "rescueplan/client/experiment/scenarios.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "rescueplan/client/io/manifest.h"
#include "rescueplan/client/io/map_formats.h"
#include "rescueplan/core/cell_text.h"
#include "rescueplan/v1/manifest.pb.h"

namespace rescueplan::client::experiment {
namespace {

constexpr int kAttemptsPerPhase = 20000;

struct Rect {
  int r0, c0, h, w;
};

// Clips a rectangle to the grid; false when nothing is left.
bool Clip(Rect* r, int rows, int cols) {
  int r1 = std::min(rows, r->r0 + r->h), c1 = std::min(cols, r->c0 + r->w);
  r->r0 = std::max(0, r->r0);
  r->c0 = std::max(0, r->c0);
  r->h = r1 - r->r0;
  r->w = c1 - r->c0;
  return r->h > 0 && r->w > 0;
}

bool TouchesKeepFree(const Rect& r, const PriorParams& p) {
  for (const Cell& k : p.keep_free) {
    const int rad = p.keep_free_radius;
    if (r.r0 <= k.row + rad && k.row - rad < r.r0 + r.h && r.c0 <= k.col + rad &&
        k.col - rad < r.c0 + r.w)
      return true;
  }
  return false;
}

double DrawProbability(const PriorParams& p, Rng& rng) {
  const double raw = rng.UniformReal(p.p_min, p.p_max);
  return std::round(raw * 20.0) / 20.0;
}

class PriorBuilder {
 public:
  PriorBuilder(const PriorParams& p, Rng& rng) : p_(p), rng_(rng) {
    prior_.rows = p.rows;
    prior_.cols = p.cols;
    prior_.resolution = 1.0;
    prior_.fixed = Grid(p.rows, p.cols);
    uncertain_.assign(std::size_t(p.rows) * p.cols, 0);
  }

  HypothesisPrior Build() {
    const double cells = double(p_.rows) * p_.cols;
    const int l = std::min(p_.rows, p_.cols);
    const double wall_target = p_.wall_share * p_.fixed_density * cells;
    for (int a = 0; a < kAttemptsPerPhase && fixed_count_ < wall_target; ++a) {
      const bool horizontal = rng_.Bernoulli(0.5);
      const int length = rng_.UniformInt(std::max(2, l / 6), std::max(3, l / 3));
      const int thick = rng_.Bernoulli(0.3) ? 2 : 1;
      const int h = horizontal ? thick : length, w = horizontal ? length : thick;
      Rect r{rng_.UniformInt(0, p_.rows - h), rng_.UniformInt(0, p_.cols - w), h, w};
      if (TouchesKeepFree(r, p_)) continue;
      AddFixed(r);
      if (rng_.Bernoulli(p_.collapse_share)) {
        const bool far_end = rng_.Bernoulli(0.5);
        const int ext = rng_.UniformInt(3, 6);
        const double prob = DrawProbability(p_, rng_);
        Rect e = r;
        if (horizontal) {
          e.w = ext;
          e.c0 = far_end ? r.c0 + r.w : r.c0 - ext;
        } else {
          e.h = ext;
          e.r0 = far_end ? r.r0 + r.h : r.r0 - ext;
        }
        if (Clip(&e, p_.rows, p_.cols) && !TouchesKeepFree(e, p_))
          AddUncertain("collapsed-wall", e, prob);
      }
    }
    const double fixed_target = p_.fixed_density * cells;
    for (int a = 0; a < kAttemptsPerPhase && fixed_count_ < fixed_target; ++a) {
      const int h = rng_.UniformInt(1, 3), w = rng_.UniformInt(1, 3);
      Rect r{rng_.UniformInt(0, p_.rows - h), rng_.UniformInt(0, p_.cols - w), h, w};
      if (TouchesKeepFree(r, p_)) continue;
      AddFixed(r);
    }
    PruneFixedCells();
    const double uncertain_target = p_.uncertain_density * cells;
    for (int a = 0; a < kAttemptsPerPhase && UncertainCount() < uncertain_target; ++a) {
      const bool rubble = rng_.Bernoulli(0.5);
      int h, w;
      if (rubble) {
        h = rng_.UniformInt(2, 4);
        w = rng_.UniformInt(2, 4);
      } else {
        const int len = rng_.UniformInt(4, 8);
        const bool vertical = rng_.Bernoulli(0.5);
        h = vertical ? len : 1;
        w = vertical ? 1 : len;
      }
      Rect r{0, 0, h, w};
      if (p_.has_corridor && rng_.Bernoulli(p_.corridor_share)) {
        const double t = rng_.Uniform01();
        const int cr = int(
            std::lround(p_.corridor_from.row + t * (p_.corridor_to.row - p_.corridor_from.row)));
        const int cc = int(
            std::lround(p_.corridor_from.col + t * (p_.corridor_to.col - p_.corridor_from.col)));
        r.r0 = cr + rng_.UniformInt(-p_.corridor_width, p_.corridor_width) - h / 2;
        r.c0 = cc + rng_.UniformInt(-p_.corridor_width, p_.corridor_width) - w / 2;
      } else {
        r.r0 = rng_.UniformInt(0, p_.rows - h);
        r.c0 = rng_.UniformInt(0, p_.cols - w);
      }
      const double prob = DrawProbability(p_, rng_);
      if (!Clip(&r, p_.rows, p_.cols) || TouchesKeepFree(r, p_)) continue;
      AddUncertain(rubble ? "rubble" : "collapsed-wall", r, prob);
    }
    return std::move(prior_);
  }

 private:
  void AddFixed(const Rect& r) {
    for (int y = r.r0; y < r.r0 + r.h; ++y)
      for (int x = r.c0; x < r.c0 + r.w; ++x)
        if (!prior_.fixed.Blocked(y, x)) {
          prior_.fixed.SetBlocked(y, x, true);
          ++fixed_count_;
        }
  }
  void AddUncertain(const char* kind, const Rect& r, double probability) {
    UncertainObstacle o;
    o.name = std::string(kind) + "-" + std::to_string(prior_.obstacles.size() + 1);
    o.probability = probability;
    for (int y = r.r0; y < r.r0 + r.h; ++y)
      for (int x = r.c0; x < r.c0 + r.w; ++x) {
        const int idx = y * p_.cols + x;
        if (prior_.fixed.Blocked(idx)) continue;  // Already blocked in every world.
        o.cells.push_back(idx);
        if (!uncertain_[idx]) {
          uncertain_[idx] = 1;
          ++uncertain_count_;
        }
      }
    if (!o.cells.empty()) prior_.obstacles.push_back(std::move(o));
  }
  double UncertainCount() const { return uncertain_count_; }
  // A collapsed wall drawn with an early wall may lie under a later fixed wall or block: such
  // cells are blocked in every world anyway, so they leave the uncertain obstacles.
  void PruneFixedCells() {
    std::vector<UncertainObstacle> kept;
    std::fill(uncertain_.begin(), uncertain_.end(), 0);
    uncertain_count_ = 0;
    for (UncertainObstacle& o : prior_.obstacles) {
      std::vector<int> cells;
      for (int idx : o.cells)
        if (!prior_.fixed.Blocked(idx)) cells.push_back(idx);
      if (cells.empty()) continue;
      for (int idx : cells)
        if (!uncertain_[idx]) {
          uncertain_[idx] = 1;
          ++uncertain_count_;
        }
      o.cells = std::move(cells);
      kept.push_back(std::move(o));
    }
    prior_.obstacles = std::move(kept);
  }

  const PriorParams& p_;
  Rng& rng_;
  HypothesisPrior prior_;
  std::vector<std::uint8_t> uncertain_;
  double fixed_count_ = 0;
  double uncertain_count_ = 0;
};

}  // namespace

HypothesisPrior MakeObstaclePrior(const PriorParams& params, Rng& rng) {
  return PriorBuilder(params, rng).Build();
}

std::vector<PaperSetSpec> PaperSetSpecs() {
  std::vector<PaperSetSpec> specs;

  // base: 50 x 50, three maps, the paper's section 4.1 query and the swapped-ends query of 4.2.
  PaperSetSpec base;
  base.name = "base";
  base.label = "base: 50x50 paper look-alike (paper sections 4.1-4.4), weights 0.4/0.3/0.3";
  base.prior.rows = base.prior.cols = 50;
  base.prior.fixed_density = 0.12;
  base.prior.uncertain_density = 0.12;
  base.prior.keep_free = {{44, 4}, {5, 48}, {44, 48}, {4, 4}};
  base.prior.has_corridor = true;
  base.prior.corridor_from = {44, 4};
  base.prior.corridor_to = {5, 48};
  base.prior.corridor_width = 6;
  base.prior_seed = 20250101;
  base.generator.samples = 200;
  base.generator.clusters = 3;
  base.generator.seed = 4101;
  base.weights = {0.4, 0.3, 0.3};
  base.queries = {{"base", {44, 4}, {5, 48}}, {"swapped_ends", {44, 48}, {4, 4}}};
  specs.push_back(base);

  // large: 100 x 100, three maps, paper section 4.5 (Figures 17-18).
  PaperSetSpec large;
  large.name = "large";
  large.label = "large: 100x100 paper look-alike (paper section 4.5), weights 0.4/0.3/0.3";
  large.prior.rows = large.prior.cols = 100;
  large.prior.fixed_density = 0.12;
  large.prior.uncertain_density = 0.12;
  large.prior.keep_free = {{92, 6}, {11, 97}};
  large.prior.has_corridor = true;
  large.prior.corridor_from = {92, 6};
  large.prior.corridor_to = {11, 97};
  large.prior.corridor_width = 10;
  large.prior_seed = 20250102;
  large.generator.samples = 200;
  large.generator.clusters = 3;
  large.generator.seed = 4501;
  large.weights = {0.4, 0.3, 0.3};
  large.queries = {{"large", {92, 6}, {11, 97}}};
  specs.push_back(large);

  // six: the base prior (the paper puts six samples "onto the initial 50 x 50 grid map"), six
  // clusters (paper section 4.5, Table 12).
  PaperSetSpec six = base;
  six.name = "six";
  six.label =
      "six: the base prior with six maps (paper section 4.5, Table 12), weights "
      "0.3/0.25/0.2/0.1/0.1/0.05";
  six.generator.clusters = 6;
  six.generator.seed = 4601;
  six.weights = {0.3, 0.25, 0.2, 0.1, 0.1, 0.05};
  six.queries = {{"six", {44, 4}, {5, 48}}};
  specs.push_back(six);
  return specs;
}

Status CheckQueries(const Scenario& scenario) {
  for (const ScenarioQuery& q : scenario.queries) {
    Status s = ValidateRequest(scenario.maps, q.start, q.goal, SearchOptions());
    if (!s.ok())
      return Status(s.code(), "scenario \"" + scenario.name + "\" query \"" + q.name + "\" " +
                                  FormatCell(q.start) + " -> " + FormatCell(q.goal) + ": " +
                                  s.message());
  }
  return Status::Ok();
}

Result<Scenario> MakePaperScenario(const PaperSetSpec& spec) {
  Rng rng(spec.prior_seed);
  HypothesisPrior prior = MakeObstaclePrior(spec.prior, rng);
  Result<MapSet> generated = GenerateHypotheses(prior, spec.generator);
  if (!generated.ok())
    return Status(generated.status().code(),
                  "scenario \"" + spec.name + "\": " + generated.status().message());
  const MapSet& g = *generated;
  if (g.size() != int(spec.weights.size()))
    return Status::FailedPrecondition(
        "scenario \"" + spec.name + "\": the generator gave " + std::to_string(g.size()) +
        " distinct hypotheses, the paper's weights need " + std::to_string(spec.weights.size()) +
        " (change the generator seed in PaperSetSpecs)");
  std::vector<int> order(g.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return g.weight(a) > g.weight(b); });
  MapSetInput in;
  in.rows = g.rows();
  in.cols = g.cols();
  in.resolution = 1.0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    Hypothesis h;
    h.name = "map" + std::to_string(k + 1);
    h.weight = spec.weights[k];
    h.grid = g.grid(order[k]);
    in.hypotheses.push_back(std::move(h));
  }
  Result<MapSet> maps = MapSet::Create(std::move(in));
  if (!maps.ok())
    return Status(maps.status().code(),
                  "scenario \"" + spec.name + "\": " + maps.status().message());
  Scenario s;
  s.name = spec.name;
  s.label = spec.label;
  s.maps = std::move(*maps);
  s.queries = spec.queries;
  Status check = CheckQueries(s);
  if (!check.ok()) return check;
  return s;
}

Status WriteScenario(const Scenario& scenario, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::InvalidArgument(dir + ": cannot create folder: " + ec.message());
  rescueplan::v1::Manifest m;
  m.set_label(scenario.label);
  m.set_rows(scenario.maps.rows());
  m.set_cols(scenario.maps.cols());
  m.set_resolution(scenario.maps.resolution());
  for (int i = 0; i < scenario.maps.size(); ++i) {
    const std::string file = "map" + std::to_string(i + 1) + ".map";
    auto* h = m.add_hypotheses();
    h->set_name(scenario.maps.hypothesis(i).name);
    h->set_weight(scenario.maps.weight(i));
    h->set_file(file);
    h->set_format(rescueplan::v1::MAP_FORMAT_MOVINGAI);
    Status s = WriteMovingAiMap(scenario.maps.grid(i), JoinPath(dir, file));
    if (!s.ok()) return s;
  }
  for (const ScenarioQuery& q : scenario.queries) {
    auto* mq = m.add_queries();
    mq->set_name(q.name);
    mq->mutable_start()->set_row(q.start.row);
    mq->mutable_start()->set_col(q.start.col);
    mq->mutable_goal()->set_row(q.goal.row);
    mq->mutable_goal()->set_col(q.goal.col);
  }
  return WriteManifest(m, JoinPath(dir, "manifest.json"));
}

Result<Scenario> LoadScenario(const std::string& dir) {
  Result<LoadedManifest> loaded = LoadManifest(JoinPath(dir, "manifest.json"));
  if (!loaded.ok()) return loaded.status();
  Result<MapSet> maps = MapSet::Create(std::move(loaded->input));
  if (!maps.ok())
    return Status(maps.status().code(),
                  JoinPath(dir, "manifest.json") + ": " + maps.status().message());
  Scenario s;
  std::filesystem::path p(dir);
  s.name = (p.has_filename() ? p.filename() : p.parent_path().filename()).string();
  s.label = loaded->manifest.label();
  s.maps = std::move(*maps);
  for (const ManifestQueryInput& q : loaded->queries)
    s.queries.push_back({q.name, q.start, q.goal});
  return s;
}

Status MakeScenarios(const std::string& out_dir, std::vector<std::string>* written) {
  for (const PaperSetSpec& spec : PaperSetSpecs()) {
    Result<Scenario> s = MakePaperScenario(spec);
    if (!s.ok()) return s.status();
    const std::string dir = JoinPath(out_dir, spec.name);
    Status w = WriteScenario(*s, dir);
    if (!w.ok()) return w;
    if (written) {
      written->push_back(JoinPath(dir, "manifest.json"));
      for (int i = 0; i < s->maps.size(); ++i)
        written->push_back(JoinPath(dir, "map" + std::to_string(i + 1) + ".map"));
    }
  }
  return Status::Ok();
}

}  // namespace rescueplan::client::experiment
