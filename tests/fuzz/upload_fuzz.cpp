// Fuzz target: upload chunk assembly (UploadAssembler) and the commit's MapSet::Create, as one
// UploadHypotheses stream is handled. The input is a stream of length-delimited
// UploadHypothesesRequest messages (see ParseDelimited) for a 6 x 7 session; APPEND appends to a
// small existing map set. An accepted stream must give whole rows x cols layers.
#include "fuzz_api.h"

namespace {

constexpr int kRows = 6, kCols = 7;
constexpr int kMaxMessages = 64;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescueplan;
  using namespace rescueplan::fuzz;
  static const MapSet existing = fuzz::SmallMapSet(kRows, kCols);
  const auto messages = fuzz::ParseDelimited<pb::UploadHypothesesRequest>(data, size, kMaxMessages);
  if (messages.empty()) return 0;
  api::SessionGeometry geometry;
  geometry.rows = kRows;
  geometry.cols = kCols;
  api::UploadAssembler upload("0123456789abcdef0123456789abcdef", geometry, kMaxHypotheses,
                              std::int64_t(1) << 20);
  for (const auto& m : messages) {
    Status s = upload.Add(m);
    if (!s.ok()) {
      FUZZ_CHECK(!s.message().empty());
      return 0;
    }
  }
  if (!upload.Finish().ok()) return 0;
  FUZZ_CHECK(upload.hypothesis_count() <= kMaxHypotheses);
  FUZZ_CHECK(upload.messages() == int(messages.size()));
  MapSetInput in;
  in.rows = kRows;
  in.cols = kCols;
  in.normalise_weights = upload.normalise_weights();
  if (upload.mode() == pb::UPLOAD_MODE_APPEND) in.hypotheses = existing.hypotheses();
  for (Hypothesis& h : upload.hypotheses()) {
    FUZZ_CHECK(h.grid.rows() == kRows && h.grid.cols() == kCols);
    in.hypotheses.push_back(h);
  }
  if (upload.has_fixed_layer()) {
    FUZZ_CHECK(upload.fixed_layer().rows() == kRows && upload.fixed_layer().cols() == kCols);
    in.fixed_layer = upload.fixed_layer();
  }
  Result<MapSet> maps = MapSet::Create(std::move(in));
  if (maps.ok()) FUZZ_CHECK(maps->rows() == kRows && maps->cols() == kCols && maps->size() > 0);
  return 0;
}
