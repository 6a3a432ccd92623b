// The stored form of a session (session_codec.h): a record decodes to what was encoded, cell for
// cell, and a damaged record is an error naming what is wrong, never a crash or a wrong map set.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>

#include "rescueplan/server/store/session_codec.h"
#include "store_backends.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<const MapSet> SmallMapsOfSize(int rows, int cols) {
  MapSetInput in;
  in.rows = rows;
  in.cols = cols;
  in.hypotheses.push_back({"only", 1.0, Grid(rows, cols)});
  return std::make_shared<const MapSet>(std::move(MapSet::Create(in)).value());
}

SessionSnapshot Sample(std::shared_ptr<const MapSet> maps) {
  SessionSnapshot s;
  s.id = "not-encoded";
  s.label = "ward 7, second floor";
  s.geometry = SmallGeometry();
  s.ttl_s = 1234;
  s.created_unix_ms = 1'700'000'123'456;
  s.expires_unix_ms = 42;  // Not encoded either: access state of the store.
  s.generation = 17;
  s.maps = std::move(maps);
  if (s.maps) s.counts = std::make_shared<const api::CellCounts>(api::CountCells(*s.maps));
  return s;
}

TEST(SessionCodecTest, ARecordWithAMapSetDecodesToWhatWasEncoded) {
  const SessionSnapshot in = Sample(SmallMaps(5, 3));
  const EncodedSession e = EncodeSession(in);
  EXPECT_EQ(e.map_bytes, std::int64_t(in.maps->MemoryBytes()));
  // Bit-packed: 20 cells of 5 hypotheses take 3 bytes each, plus names and weights.
  EXPECT_LT(e.maps.size(), 5u * (3 + 4 + 2 + 8) + 8);
  SessionSnapshot out;
  ASSERT_TRUE(DecodeSessionHead(e.head, &out).ok());
  EXPECT_EQ(out.label, in.label);
  EXPECT_EQ(out.geometry.rows, 4);
  EXPECT_EQ(out.geometry.cols, 5);
  EXPECT_EQ(out.geometry.origin_y, -2.0);
  EXPECT_EQ(out.ttl_s, 1234);
  EXPECT_EQ(out.created_unix_ms, in.created_unix_ms);
  EXPECT_EQ(out.generation, 17u);
  EXPECT_TRUE(out.id.empty());
  EXPECT_EQ(out.expires_unix_ms, 0);
  ASSERT_NE(out.counts, nullptr);
  EXPECT_EQ(out.counts->fixed_cells, in.counts->fixed_cells);
  EXPECT_EQ(out.counts->random_cells, in.counts->random_cells);
  EXPECT_EQ(out.counts->blocked_cells, in.counts->blocked_cells);
  auto maps = DecodeMapSet(e.maps, out.geometry);
  ASSERT_TRUE(maps.ok()) << maps.status().ToString();
  ExpectSameMaps(**maps, *in.maps);
  EXPECT_EQ((*maps)->fixed().data(), in.maps->fixed().data());
  EXPECT_EQ((*maps)->blocked_mask(), in.maps->blocked_mask());
}

TEST(SessionCodecTest, ARecordWithoutMapsHasNoCountsAndNoMapBytes) {
  const EncodedSession e = EncodeSession(Sample(nullptr));
  EXPECT_TRUE(e.maps.empty());
  EXPECT_EQ(e.map_bytes, 0);
  SessionSnapshot out;
  ASSERT_TRUE(DecodeSessionHead(e.head, &out).ok());
  EXPECT_EQ(out.counts, nullptr);
  EXPECT_EQ(out.label, "ward 7, second floor");
}

TEST(SessionCodecTest, EveryTruncationOfARecordIsRejected) {
  const EncodedSession e = EncodeSession(Sample(SmallMaps(3)));
  for (std::size_t n = 0; n < e.head.size(); ++n) {
    SessionSnapshot out;
    Status s = DecodeSessionHead(std::string_view(e.head).substr(0, n), &out);
    EXPECT_EQ(s.code(), StatusCode::kInternal) << "head cut at " << n;
  }
  for (std::size_t n = 0; n < e.maps.size(); ++n) {
    auto m = DecodeMapSet(std::string_view(e.maps).substr(0, n), SmallGeometry());
    EXPECT_EQ(m.status().code(), StatusCode::kInternal) << "maps cut at " << n;
  }
  SessionSnapshot out;
  EXPECT_THAT(DecodeSessionHead(e.head + "x", &out).message(), HasSubstr("trailing"));
}

TEST(SessionCodecTest, AnUnknownVersionOrABadWeightIsNamed) {
  EncodedSession e = EncodeSession(Sample(SmallMaps(2)));
  std::string head = e.head;
  head[0] = char(99);
  SessionSnapshot out;
  EXPECT_THAT(DecodeSessionHead(head, &out).message(), HasSubstr("version 99"));
  // Weight of hypothesis 0 (after version, count, name length and "h0") set to -1.
  std::string maps = e.maps;
  const double bad = -1.0;
  std::memcpy(&maps[1 + 4 + 4 + 2], &bad, sizeof bad);
  auto m = DecodeMapSet(maps, SmallGeometry());
  EXPECT_EQ(m.status().code(), StatusCode::kInternal);
  EXPECT_THAT(m.status().message(), HasSubstr("weight"));
}

TEST(SessionCodecTest, ABeliefDecodesToTheSameOverlayCountsAndPosterior) {
  auto prior = SmallMaps(4, 1);
  auto belief = Belief::Create(prior, 0.2);
  ASSERT_TRUE(belief.ok());
  Observation o;
  o.free_cells = {{0, 1}, {2, 2}};
  o.blocked_cells = {{1, 2}, {3, 4}};
  o.patches.push_back({{1, 0}, {{0, -1, 1}}});  // (1, 2) blocked again: allowed.
  ASSERT_TRUE(belief->Observe(o).ok());
  const std::string data = EncodeBelief(*belief);
  EXPECT_LE(data.size(), 1u + 8 + 8 + 5);  // 20 cells: 5 bytes of 2-bit codes.
  auto back = DecodeBelief(data, prior);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->overlay(), belief->overlay());
  EXPECT_EQ(back->known_cells(), belief->known_cells());
  EXPECT_EQ(back->mismatch_factor(), 0.2);
  for (int i = 0; i < prior->size(); ++i) {
    EXPECT_EQ(back->wrong(i), belief->wrong(i)) << i;
    EXPECT_EQ(back->right(i), belief->right(i)) << i;
  }
  EXPECT_EQ(back->PosteriorWeights(), belief->PosteriorWeights());
  // Another grid, a cut or a bad code: an error, never a wrong belief.
  EXPECT_EQ(DecodeBelief(data, SmallMapsOfSize(3, 3)).status().code(), StatusCode::kInternal);
  EXPECT_EQ(DecodeBelief(data.substr(0, data.size() - 1), prior).status().code(),
            StatusCode::kInternal);
  std::string bad = data;
  bad.back() = char(0xff);
  EXPECT_EQ(DecodeBelief(bad, prior).status().code(), StatusCode::kInternal);
}

}  // namespace
}  // namespace rescueplan::server::testing
