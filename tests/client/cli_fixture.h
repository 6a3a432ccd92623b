// What the CLI tests share: the small example and the MovingAI maps, the built `rescueplan`
// binary run with arguments, the one-line error check, and a fixture with one real
// rescueplan-server per test suite.
//
// The small example (tests/client/data/small, 5 x 7 cells, 1 m) has three hypotheses: "open"
// (w 0.5, no obstacle), "wall_top" (w 0.25, column 3 blocked in rows 0..3) and "wall_bottom"
// (w 0.25, column 3 blocked in rows 1..4); from (2,0) to (2,6) a wall world's optimum is
// 4 sqrt 2 + 2 (cli_test.cpp derives it by hand).
//
// Thread-safety: used from one test thread.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cli_runner.h"

namespace rescueplan::client::testing {

inline const std::string kBinary = RESCUEPLAN_CLIENT_BINARY;
inline const std::string kSmall = std::string(RESCUEPLAN_CLIENT_TEST_DATA) + "/small";
inline const std::string kManifest = kSmall + "/manifest.json";
inline const double kWallOpt = 4 * std::sqrt(2.0) + 2;
inline const std::string kMovingAi = std::string(RESCUEPLAN_TEST_DATA) + "/movingai";

// The `rescueplan` binary with `args`, waited for at most 300 s.
inline RunResult Cli(std::vector<std::string> args, const std::vector<std::string>& env = {}) {
  args.insert(args.begin(), kBinary);
  return Run(args, 300, env);
}

// A failure is exactly one stderr line naming the command and a status code.
inline void ExpectOneErrorLine(const RunResult& r, const std::string& command,
                               const std::string& code) {
  EXPECT_NE(r.exit_code, 0) << r.out;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("rescueplan " + command + ": " + code + ": "), std::string::npos) << r.err;
}

// One real rescueplan-server for all the tests of a suite.
class CliServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = new ServerProcess(RESCUEPLAN_SERVER_BINARY); }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(server_->ok()) << "server did not start:\n" << server_->log();
  }
  std::string Address() const { return server_->address(); }
  // Uploads the small example; its session id.
  std::string Upload() {
    RunResult r = Cli({"upload", "--address", Address(), "--manifest", kManifest});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::string id = r.out;
    while (!id.empty() && (id.back() == '\n' || id.back() == '\r')) id.pop_back();
    return id;
  }
  static inline ServerProcess* server_ = nullptr;
};

}  // namespace rescueplan::client::testing
