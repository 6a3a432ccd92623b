// UploadHypotheses: encodings, row chunks, fixed layer, replace vs append, atomicity, limits.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "rescueplan/core/map_set.h"
#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

using ::testing::HasSubstr;

class UploadTest : public ServiceFixture {};

std::vector<std::string> RowsOf(const pb::GetSessionResponse& r, int h) {
  return {r.session().hypotheses(h).rows().begin(), r.session().hypotheses(h).rows().end()};
}

TEST_F(UploadTest, TextRowsBytesAndSparseCellsGiveTheSameMaps) {
  const auto rows = WallRows(true, false);
  // Text rows.
  const std::string a = CreateSession();
  ASSERT_TRUE(Upload(a, {{"A", 1.0, rows}}).ok());
  // One byte per cell.
  const std::string b = CreateSession();
  {
    pb::UploadHypothesesRequest m;
    m.set_session_id(b);
    m.mutable_hypothesis()->set_name("A");
    m.mutable_hypothesis()->set_weight(1.0);
    std::string bytes;
    for (const auto& r : rows)
      for (char c : r) bytes.push_back(c == '#' ? 7 : 0);  // Any non-zero byte is blocked.
    m.mutable_hypothesis()->set_cells(bytes);
    ASSERT_TRUE(UploadMessages({m}).ok());
  }
  // Sparse blocked cells.
  const std::string c = CreateSession();
  {
    pb::UploadHypothesesRequest m;
    m.set_session_id(c);
    m.mutable_hypothesis()->set_name("A");
    m.mutable_hypothesis()->set_weight(1.0);
    for (int r = 0; r < 10; ++r)
      for (int col = 0; col < 10; ++col)
        if (rows[r][col] == '#') *m.mutable_hypothesis()->add_blocked_cells() = MakeCell(r, col);
    ASSERT_TRUE(UploadMessages({m}).ok());
  }
  pb::GetSessionResponse ra, rb, rc;
  ASSERT_TRUE(Get(a, &ra, true).ok());
  ASSERT_TRUE(Get(b, &rb, true).ok());
  ASSERT_TRUE(Get(c, &rc, true).ok());
  EXPECT_EQ(RowsOf(ra, 0), rows);
  EXPECT_EQ(RowsOf(rb, 0), rows);
  EXPECT_EQ(RowsOf(rc, 0), rows);
}

TEST_F(UploadTest, RowChunksAssembleOneHypothesis) {
  const auto rows = WallRows(false, true);
  const std::string id = CreateSession();
  std::vector<pb::UploadHypothesesRequest> msgs;
  pb::UploadHypothesesRequest header;  // A header-only first message is allowed.
  header.set_session_id(id);
  msgs.push_back(header);
  for (int chunk = 0; chunk < 3; ++chunk) {
    pb::UploadHypothesesRequest m;
    auto* h = m.mutable_hypothesis();
    h->set_continuation(chunk > 0);
    if (chunk == 0) {
      h->set_name("chunked");
      h->set_weight(1.0);
    }
    for (int r = chunk * 4; r < std::min(10, chunk * 4 + 4); ++r) h->add_rows(rows[r]);
    msgs.push_back(m);
  }
  pb::UploadHypothesesResponse resp;
  grpc::Status st = UploadMessages(msgs, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(resp.hypotheses_received(), 1);
  EXPECT_EQ(resp.messages_received(), 4);
  pb::GetSessionResponse got;
  ASSERT_TRUE(Get(id, &got, true).ok());
  EXPECT_EQ(RowsOf(got, 0), rows);
  EXPECT_EQ(got.session().hypotheses(0).name(), "chunked");
}

TEST_F(UploadTest, FixedLayerIsOredIntoEveryHypothesis) {
  const std::string id = CreateSession();
  auto msgs = Messages(id, DefaultHypotheses());
  pb::UploadHypothesesRequest fixed;
  *fixed.mutable_fixed_layer()->add_blocked_cells() = MakeCell(0, 2);
  msgs.push_back(fixed);
  ASSERT_TRUE(UploadMessages(msgs).ok());
  pb::GetSessionResponse got;
  ASSERT_TRUE(Get(id, &got, true).ok());
  EXPECT_EQ(got.session().hypotheses(0).rows(0)[2], '#');
  EXPECT_EQ(got.session().hypotheses(1).rows(0)[2], '#');
  EXPECT_EQ(got.session().fixed_cells(), 9);
}

TEST_F(UploadTest, FailingHalfWayLeavesTheSessionUnchanged) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  pb::PlanResponse plan_before;
  ASSERT_TRUE(Plan(PlanRequestFor(id, 0, 0, 0, 9), &plan_before).ok());
  const std::string before = StoredState(id);

  // Message 0: a good hypothesis, rows 0..4; message 1: its rows 5..9; message 2: a second
  // hypothesis whose third row is one character short.
  const auto good = WallRows(false, true);
  auto bad_rows = WallRows(false, false);
  bad_rows[2] = ".........";
  std::vector<pb::UploadHypothesesRequest> msgs(3);
  msgs[0].set_session_id(id);
  msgs[0].mutable_hypothesis()->set_name("new");
  msgs[0].mutable_hypothesis()->set_weight(0.5);
  for (int r = 0; r < 5; ++r) msgs[0].mutable_hypothesis()->add_rows(good[r]);
  msgs[1].mutable_hypothesis()->set_continuation(true);
  for (int r = 5; r < 10; ++r) msgs[1].mutable_hypothesis()->add_rows(good[r]);
  msgs[2].mutable_hypothesis()->set_name("broken");
  msgs[2].mutable_hypothesis()->set_weight(0.5);
  for (const auto& r : bad_rows) msgs[2].mutable_hypothesis()->add_rows(r);
  grpc::Status st = UploadMessages(msgs);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("upload message 2"));
  EXPECT_THAT(st.error_message(), HasSubstr("hypothesis 1 ('broken')"));
  EXPECT_THAT(st.error_message(), HasSubstr("row 2"));

  EXPECT_EQ(StoredState(id), before);
  pb::PlanResponse plan_after;
  ASSERT_TRUE(Plan(PlanRequestFor(id, 0, 0, 0, 9), &plan_after).ok());
  EXPECT_EQ(plan_after.primary().SerializeAsString().size(),
            plan_before.primary().SerializeAsString().size());
  EXPECT_EQ(plan_after.primary().summary().weighted_length(),
            plan_before.primary().summary().weighted_length());
  EXPECT_EQ(plan_after.session_generation(), 1u);
}

TEST_F(UploadTest, ErrorsNameTheProblemAndChangeNothing) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, DefaultHypotheses()).ok());
  const std::string before = StoredState(id);
  struct Case {
    std::vector<TestHypothesis> hyps;
    const char* needle;
  };
  auto rows = WallRows(false, false);
  auto bad_char = rows;
  bad_char[4][3] = 'x';
  auto short_map = rows;
  short_map.pop_back();
  const Case cases[] = {
      {{{"a", 0.5, rows}, {"b", 0.6, rows}}, "sum"},  // Weights sum to 1.1.
      {{{"a", -1, rows}}, "weight"},                  // Negative weight.
      {{{"a", 1.0, bad_char}}, "row 4, col 3"},       // Unknown character.
      {{{"a", 1.0, short_map}}, "9 rows received"},   // Too few rows.
  };
  for (const Case& c : cases) {
    grpc::Status st = Upload(id, c.hyps);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.needle;
    EXPECT_THAT(st.error_message(), HasSubstr(c.needle));
    EXPECT_EQ(StoredState(id), before) << c.needle;
  }
  // An empty stream, and a stream without a session id.
  EXPECT_EQ(UploadMessages({}).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  pb::UploadHypothesesRequest anonymous;
  anonymous.mutable_hypothesis()->set_weight(1);
  EXPECT_EQ(UploadMessages({anonymous}).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // A second message that names another session.
  auto msgs = Messages(id, DefaultHypotheses());
  msgs[1].set_session_id("ffffffffffffffffffffffffffffffff");
  grpc::Status st = UploadMessages(msgs);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("session_id"));
  EXPECT_EQ(StoredState(id), before);
}

TEST_F(UploadTest, AppendAddsAndReplaceReplaces) {
  const std::string id = CreateSession();
  ASSERT_TRUE(Upload(id, {{"A", 1.0, WallRows(true, false)}}).ok());
  // Appending without normalising: 1.0 + 1.0 does not sum to 1; nothing changes.
  const std::string before = StoredState(id);
  grpc::Status st = Upload(id, {{"B", 1.0, WallRows(false, false)}}, pb::UPLOAD_MODE_APPEND);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("append mode"));
  EXPECT_EQ(StoredState(id), before);
  // With normalising, weights 1 : 3 become 0.25 : 0.75.
  pb::UploadHypothesesResponse resp;
  st = Upload(id, {{"B", 3.0, WallRows(false, false)}}, pb::UPLOAD_MODE_APPEND, true, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(resp.session().hypotheses_size(), 2);
  EXPECT_EQ(resp.session().hypotheses(0).name(), "A");
  EXPECT_EQ(resp.session().hypotheses(1).name(), "B");
  EXPECT_NEAR(resp.session().hypotheses(0).weight(), 0.25, 1e-12);
  EXPECT_NEAR(resp.session().hypotheses(1).weight(), 0.75, 1e-12);
  EXPECT_EQ(resp.session().generation(), 2u);
  // Replace: only the new one is left.
  st = Upload(id, {{"C", 1.0, WallRows(false, true)}}, pb::UPLOAD_MODE_REPLACE, false, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(resp.session().hypotheses_size(), 1);
  EXPECT_EQ(resp.session().hypotheses(0).name(), "C");
  EXPECT_EQ(resp.session().generation(), 3u);
}

class UploadLimitsTest : public ServiceFixture {
 protected:
  std::int64_t one_ = 0;
  void SetUp() override {
    ServerConfig c = TestConfig();
    c.limits.max_hypotheses = 2;
    c.limits.max_sessions = 3;
    // Room for one map set of two 10 x 10 hypotheses and a half, measured with the core.
    MapSetInput in;
    in.rows = in.cols = 10;
    for (int i = 0; i < 2; ++i) in.hypotheses.push_back({"h", 0.5, Grid(10, 10)});
    Result<MapSet> probe = MapSet::Create(in);
    ASSERT_TRUE(probe.ok());
    one_ = std::int64_t(probe->MemoryBytes());
    c.limits.max_memory_bytes = one_ + one_ / 2;
    StartServer(c);
  }
};

TEST_F(UploadLimitsTest, LimitsAreResourceExhausted) {
  const std::string id = CreateSession();
  const auto rows = WallRows(false, false);
  grpc::Status st = Upload(id, {{"a", 0.3, rows}, {"b", 0.3, rows}, {"c", 0.4, rows}});
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-hypotheses"));
  ASSERT_TRUE(Upload(id, {{"a", 0.5, rows}, {"b", 0.5, rows}}).ok());
  st = Upload(id, {{"c", 1.0, rows}}, pb::UPLOAD_MODE_APPEND, true);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);

  // Memory: the first session's map set fits; a second one would pass the limit.
  EXPECT_EQ(server_->service().store().memory_bytes(), one_);
  const std::string id2 = CreateSession();
  const std::string before = StoredState(id2);
  grpc::Status s2 = Upload(id2, {{"a", 0.5, rows}, {"b", 0.5, rows}});
  EXPECT_EQ(s2.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(s2.error_message(), HasSubstr("--max-memory-bytes"));
  EXPECT_EQ(StoredState(id2), before);
  EXPECT_EQ(server_->service().store().memory_bytes(), one_);
  // After deleting the first session there is room again.
  ASSERT_TRUE(Delete(id).ok());
  EXPECT_TRUE(Upload(id2, {{"a", 0.5, rows}, {"b", 0.5, rows}}).ok());
  const std::string id3 = CreateSession();
  (void)id3;

  // Sessions: three exist (id was deleted: id2, id3 and one more); a fourth is refused.
  CreateSession();
  pb::CreateSessionRequest req;
  req.set_rows(10);
  req.set_cols(10);
  pb::CreateSessionResponse resp;
  st = UnaryCall(*stub_, &Stub::CreateSession, req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_THAT(st.error_message(), HasSubstr("--max-sessions"));
}

}  // namespace
}  // namespace rescueplan::server::testing
