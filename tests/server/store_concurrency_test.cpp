// The server's own synchronisation without gRPC in the way: many threads on one SessionStore
// (writers going through SessionStore::Update as the service does, readers, deleters, the sweeper)
// and on one WorkerPool (submitters racing Stop). Checked for results here, and for data races in
// the ThreadSanitizer build (tests/CMakeLists.txt, RESCUEPLAN_TSAN_SERVER_TESTS), where gRPC's
// uninstrumented threads cannot hide or fake a report.
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "rescueplan/server/store/memory_session_store.h"
#include "rescueplan/server/rpc/worker_pool.h"
#include "store_values.h"

namespace rescueplan::server {
namespace {

using testing::FreeMaps;

// Every session belongs to one tenant (server/include/rescueplan/server/security/auth.h); this test
// needs only one.
const std::string kTenant = "t";

TEST(StoreConcurrencyTest, WritersReadersAndDeletersKeepOneConsistentState) {
  MemorySessionStore store(testing::StoreLimits(64, 1 << 24));
  store.StartSweeper(std::chrono::milliseconds(1));
  auto shared = store.Create(kTenant, "shared", {4, 4}, 600);
  ASSERT_TRUE(shared.ok());
  const std::string id = shared->id;
  constexpr int kWriters = 3, kCommits = 40, kReaders = 3, kReads = 200, kChurn = 40;
  std::atomic<int> unexpected{0};
  std::vector<std::thread> threads;
  // Writers: the service's one write path (Update: writer lock and generation check inside).
  for (int w = 0; w < kWriters; ++w)
    threads.emplace_back([&, w] {
      for (int i = 0; i < kCommits; ++i) {
        Result<SessionSnapshot> done =
            store.Update(kTenant, id, [&](const SessionSnapshot&) -> Result<api::SessionChange> {
              return api::SessionChange::ReplaceMaps(FreeMaps(1 + (w + i) % 3));
            });
        if (!done.ok()) ++unexpected;
      }
    });
  // Readers: every snapshot is whole (a map set with 1..3 hypotheses once committed).
  for (int r = 0; r < kReaders; ++r)
    threads.emplace_back([&] {
      for (int i = 0; i < kReads; ++i) {
        Result<SessionSnapshot> s = store.Get(kTenant, id);
        if (!s.ok()) {
          ++unexpected;
          continue;
        }
        if (s->generation > 0 && (!s->maps || s->maps->size() < 1 || s->maps->size() > 3))
          ++unexpected;
        std::string next;
        (void)store.List(kTenant, "", 10, &next);
      }
    });
  // Churn: other sessions created, filled, deleted; short-lived ones left to the sweeper.
  threads.emplace_back([&] {
    for (int i = 0; i < kChurn; ++i) {
      auto s = store.Create(kTenant, "churn", {4, 4}, i % 2 ? 600 : 0);
      if (!s.ok()) {
        ++unexpected;
        continue;
      }
      (void)store.Update(kTenant, s->id, [](const SessionSnapshot&) -> Result<api::SessionChange> {
        return api::SessionChange::ReplaceMaps(FreeMaps(2));
      });
      if (i % 2) (void)store.Delete(kTenant, s->id);
    }
  });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(unexpected.load(), 0);
  Result<SessionSnapshot> last = store.Get(kTenant, id);
  ASSERT_TRUE(last.ok());
  EXPECT_EQ(last->generation, std::uint64_t(kWriters * kCommits));
  // The byte count is the sum over the sessions still alive.
  std::int64_t sum = 0;
  std::string next;
  Result<std::vector<SessionSnapshot>> alive = store.List(kTenant, "", 64, &next);
  ASSERT_TRUE(alive.ok());
  for (const SessionSnapshot& s : *alive)
    if (s.maps) sum += std::int64_t(s.maps->MemoryBytes());
  EXPECT_EQ(store.memory_bytes(), sum);
}

TEST(StoreConcurrencyTest, PoolRunsEveryAcceptedJobWhileSubmittersRaceStop) {
  std::atomic<int> accepted{0}, ran{0}, finished{0};
  {
    WorkerPool pool(3, 1000);
    std::vector<std::thread> submitters;
    for (int t = 0; t < 4; ++t)
      submitters.emplace_back([&] {
        for (int i = 0; i < 200; ++i)
          if (pool.TrySubmit([&] { ++ran; })) ++accepted;
        ++finished;
      });
    // Stops half-way through the submissions (or once they all ended, whichever comes first).
    std::thread stopper([&] {
      while (accepted.load() < 100 && finished.load() < 4) std::this_thread::yield();
      pool.Stop();
    });
    for (std::thread& t : submitters) t.join();
    stopper.join();
    EXPECT_FALSE(pool.TrySubmit([] {}));  // Stopped: refused, not lost.
  }
  EXPECT_GE(accepted.load(), 100);
  EXPECT_EQ(ran.load(), accepted.load());  // Stop ran what it had accepted.
}

}  // namespace
}  // namespace rescueplan::server
