// Writes the binary seed inputs of the protobuf fuzz targets (upload, convert) into
// tests/fuzz/corpus/<target>/ as named files: valid requests of every shape the service accepts
// and a few broken ones. Run by hand after changing the API (scripts/fuzz.sh --make-seeds); the
// output is committed. Usage: rescueplan_fuzz_make_seeds <corpus folder>
#include <fstream>
#include <iostream>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "fuzz_api.h"

namespace {

namespace pb = ::rescueplan::v1;

void Write(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) std::cerr << "cannot write " << path << "\n";
}

// The delimited stream upload_fuzz reads.
std::string Stream(const std::vector<pb::UploadHypothesesRequest>& messages) {
  std::string out;
  {
    google::protobuf::io::StringOutputStream raw(&out);
    google::protobuf::io::CodedOutputStream coded(&raw);
    for (const auto& m : messages) {
      coded.WriteVarint32(std::uint32_t(m.ByteSizeLong()));
      m.SerializeToCodedStream(&coded);
    }
  }
  return out;
}

pb::UploadHypothesesRequest First(pb::UploadMode mode) {
  pb::UploadHypothesesRequest m;
  m.set_session_id("0123456789abcdef0123456789abcdef");
  m.set_mode(mode);
  return m;
}

pb::UploadHypothesesRequest Rows(pb::UploadHypothesesRequest m, const std::string& name,
                                 double weight, std::vector<std::string> rows, bool cont = false) {
  auto* h = m.mutable_hypothesis();
  h->set_continuation(cont);
  if (!cont) {
    h->set_name(name);
    h->set_weight(weight);
  }
  for (auto& r : rows) h->add_rows(r);
  return m;
}

void UploadSeeds(const std::string& dir) {
  const std::vector<std::string> open(6, std::string(7, '.'));
  std::vector<std::string> wall = open;
  for (int r = 0; r < 5; ++r) wall[std::size_t(r)][3] = '#';
  const auto replace = First(pb::UPLOAD_MODE_REPLACE);
  Write(dir + "/replace_two_rows",
        Stream({Rows(replace, "open", 0.5, open), Rows({}, "wall", 0.5, wall)}));
  // One hypothesis in two chunks (continuation), then a fixed layer as bytes.
  pb::UploadHypothesesRequest fixed;
  fixed.mutable_fixed_layer()->set_cells(std::string(6 * 7, '\0').replace(0, 1, 1, '\1'));
  Write(dir + "/continuation_fixed_cells",
        Stream({Rows(replace, "a", 1.0, {open.begin(), open.begin() + 3}),
                Rows({}, "", 0, {wall.begin() + 3, wall.end()}, true), fixed}));
  // Sparse blocked cells, normalised weights, appended to the session's maps.
  auto append = First(pb::UPLOAD_MODE_APPEND);
  append.set_normalise_weights(true);
  auto* h = append.mutable_hypothesis();
  h->set_name("sparse");
  h->set_weight(2.0);
  for (int r = 0; r < 4; ++r) {
    auto* c = h->add_blocked_cells();
    c->set_row(r);
    c->set_col(5);
  }
  Write(dir + "/append_sparse_normalised", Stream({append}));
  // Dense cells bytes for a whole hypothesis.
  auto cells = First(pb::UPLOAD_MODE_UNSPECIFIED);
  cells.mutable_hypothesis()->set_weight(1.0);
  cells.mutable_hypothesis()->set_cells(std::string(6 * 7, '\0'));
  Write(dir + "/cells_bytes", Stream({cells}));
  // Broken: a continuation with nothing open; a short row; rows and cells mixed; truncated.
  Write(dir + "/bad_continuation_first", Stream({Rows(replace, "", 0, open, true)}));
  Write(dir + "/bad_short_row", Stream({Rows(replace, "x", 1.0, {"...."})}));
  auto mixed = Rows(replace, "m", 1.0, open);
  mixed.mutable_hypothesis()->set_cells(std::string(7, '\0'));
  Write(dir + "/bad_rows_and_cells", Stream({mixed}));
  Write(dir + "/bad_weights_sum",
        Stream({Rows(replace, "a", 0.3, open), Rows({}, "b", 0.3, open)}));
  const std::string whole = Stream({Rows(replace, "open", 0.5, open), Rows({}, "wall", 0.5, wall)});
  Write(dir + "/bad_truncated", whole.substr(0, whole.size() / 2));
}

pb::Cell C(int r, int c) {
  pb::Cell cell;
  cell.set_row(r);
  cell.set_col(c);
  return cell;
}

void ConvertSeeds(const std::string& dir) {
  auto tagged = [](char tag, const google::protobuf::Message& m) {
    return std::string(1, tag) + m.SerializeAsString();
  };
  pb::CreateSessionRequest create;
  create.set_rows(64);
  create.set_cols(48);
  create.set_resolution(0.05);
  create.set_origin_x(-1.5);
  create.set_label("site");
  create.set_ttl_seconds(600);
  Write(dir + "/create_ok", tagged(0, create));
  create.set_resolution(-1);
  Write(dir + "/create_bad_resolution", tagged(0, create));

  pb::PlanRequest plan;
  plan.set_session_id("0123456789abcdef0123456789abcdef");
  *plan.mutable_start() = C(1, 1);
  *plan.mutable_goal() = C(10, 10);
  plan.mutable_options()->set_gamma(1.2);
  Write(dir + "/plan_fused", tagged(1, plan));
  plan.set_include_baselines(true);
  plan.mutable_options()->set_repair(pb::REPAIR_RULE_REPLAN);
  Write(dir + "/plan_baselines_replan", tagged(1, plan));
  plan.set_include_baselines(false);
  plan.set_strategy(pb::STRATEGY_MAP_K);
  plan.set_map_index(2);
  plan.mutable_options()->set_connectivity(pb::CONNECTIVITY_FOUR);
  Write(dir + "/plan_mapk_four", tagged(1, plan));
  plan.set_strategy(pb::STRATEGY_EXACT);
  plan.mutable_options()->set_exact_state_budget(5000);
  Write(dir + "/plan_exact", tagged(1, plan));
  plan.set_strategy(pb::STRATEGY_AUTO);
  plan.mutable_start_world()->set_x(-1.0);
  plan.mutable_start_world()->set_y(8.0);
  plan.mutable_goal_world()->set_x(3.5);
  plan.mutable_goal_world()->set_y(3.2);
  plan.mutable_options()->set_heuristic(pb::HEURISTIC_EUCLIDEAN);
  plan.mutable_options()->set_allow_corner_cutting(true);
  plan.set_time_limit_ms(1000);
  Write(dir + "/plan_auto_world", tagged(1, plan));
  plan.mutable_options()->set_gamma(0.5);
  Write(dir + "/plan_bad_gamma", tagged(1, plan));

  pb::EvaluatePathRequest eval;
  eval.set_session_id("0123456789abcdef0123456789abcdef");
  for (int k = 1; k <= 10; ++k) *eval.add_path() = C(k, k);
  Write(dir + "/evaluate_diagonal", tagged(2, eval));
  *eval.add_path() = C(40, 3);
  Write(dir + "/evaluate_bad_outside", tagged(2, eval));

  pb::GenerateHypothesesRequest gen;
  gen.set_session_id("0123456789abcdef0123456789abcdef");
  gen.mutable_fixed()->add_blocked_cells()->CopyFrom(C(0, 0));
  auto* o = gen.add_obstacles();
  o->set_name("door");
  o->set_probability(0.4);
  auto* rect = o->add_rectangles();
  rect->set_row(2);
  rect->set_col(5);
  rect->set_height(4);
  rect->set_width(1);
  auto* o2 = gen.add_obstacles();
  o2->set_probability(0.7);
  *o2->add_cells() = C(8, 8);
  gen.set_samples(60);
  gen.set_clusters(3);
  gen.set_seed(7);
  Write(dir + "/generate_two_obstacles", tagged(3, gen));
  o->set_probability(1.5);
  Write(dir + "/generate_bad_probability", tagged(3, gen));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " <corpus folder>\n";
    return 2;
  }
  const std::string root = argv[1];
  UploadSeeds(root + "/upload");
  ConvertSeeds(root + "/convert");
  return 0;
}
