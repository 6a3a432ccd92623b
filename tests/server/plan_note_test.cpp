// PlanResponse.note: set when STRATEGY_EXACT is asked for under the local repair rule,
// where exact is not optimal; empty otherwise. And the descriptor set CMake writes carries the
// proto comments (what `grpcurl -protoset ... describe` shows).
#include <google/protobuf/descriptor.pb.h>

#include <fstream>
#include <sstream>

#include "service_fixture.h"

namespace rescueplan::server::testing {
namespace {

class PlanNoteTest : public ServiceFixture {
 protected:
  pb::PlanResponse PlanWith(pb::Strategy strategy, pb::RepairRule repair) {
    const std::string id = CreateSession();
    EXPECT_TRUE(Upload(id, DefaultHypotheses()).ok());
    pb::PlanRequest req = PlanRequestFor(id, 0, 0, 0, 9);
    req.set_strategy(strategy);
    req.mutable_options()->set_repair(repair);
    pb::PlanResponse resp;
    grpc::Status st = Plan(req, &resp);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return resp;
  }
};

TEST_F(PlanNoteTest, ExactUnderLocalSaysItIsOptimalOnlyUnderReplan) {
  const pb::PlanResponse local = PlanWith(pb::STRATEGY_EXACT, pb::REPAIR_RULE_LOCAL);
  EXPECT_NE(local.note().find("REPAIR_RULE_REPLAN"), std::string::npos) << local.note();
  EXPECT_NE(local.note().find("not optimal"), std::string::npos) << local.note();
  EXPECT_EQ(PlanWith(pb::STRATEGY_EXACT, pb::REPAIR_RULE_UNSPECIFIED).note(), local.note());
  EXPECT_EQ(PlanWith(pb::STRATEGY_EXACT, pb::REPAIR_RULE_REPLAN).note(), "");
  EXPECT_EQ(PlanWith(pb::STRATEGY_FUSED, pb::REPAIR_RULE_LOCAL).note(), "");
  EXPECT_EQ(PlanWith(pb::STRATEGY_AUTO, pb::REPAIR_RULE_LOCAL).note(), "");
}

TEST(Protoset, CarriesTheProtoComments) {
  std::ifstream in(RESCUEPLAN_PROTOSET, std::ios::binary);
  ASSERT_TRUE(in) << "missing " << RESCUEPLAN_PROTOSET;
  std::stringstream bytes;
  bytes << in.rdbuf();
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(bytes.str()));
  bool service_comment = false, note_comment = false, rows_comment = false;
  for (const auto& file : set.file())
    for (const auto& loc : file.source_code_info().location()) {
      const std::string& c = loc.leading_comments();
      auto has = [&c](const char* text) { return c.find(text) != std::string::npos; };
      service_comment = service_comment || has("The multi-map planning service");
      note_comment = note_comment || has("optimal only under");
      rows_comment = rows_comment || has("'#', '@', 'O', 'T', 'W' blocked");
    }
  EXPECT_TRUE(service_comment);
  EXPECT_TRUE(note_comment);
  EXPECT_TRUE(rows_comment);
}

}  // namespace
}  // namespace rescueplan::server::testing
