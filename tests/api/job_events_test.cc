#include "api/job_events.h"

#include <gtest/gtest.h>

#include <thread>

namespace utcell::api {
namespace {

TEST(JobEvents, LatestNewerThanSeen) {
  JobEvents events;
  EXPECT_FALSE(events.Latest("a", 0));
  events.Publish("a", {{"state", "queued"}});
  auto first = events.Latest("a", 0);
  ASSERT_TRUE(first);
  EXPECT_FALSE(events.Latest("a", first->seq));
  events.Publish("a", {{"state", "scanning"}});
  auto second = events.Latest("a", first->seq);
  ASSERT_TRUE(second);
  EXPECT_GT(second->seq, first->seq);
  EXPECT_EQ(second->snapshot["state"], "scanning");
}

TEST(JobEvents, EvictsOldestBeyondCapacity) {
  JobEvents events(2);
  events.Publish("a", {});
  events.Publish("b", {});
  events.Publish("c", {});
  EXPECT_FALSE(events.Latest("a", 0));
  EXPECT_TRUE(events.Latest("b", 0));
  EXPECT_TRUE(events.Latest("c", 0));
  events.Publish("b", {});  // refreshed: now "c" is oldest
  events.Publish("d", {});
  EXPECT_FALSE(events.Latest("c", 0));
  EXPECT_TRUE(events.Latest("b", 0));
}

TEST(JobEvents, ConcurrentPublishersKeepSequenceIncreasing) {
  JobEvents events;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&events, t] {
      for (int i = 0; i < 1000; ++i)
        events.Publish("job" + std::to_string(t), {{"i", i}});
    });
  }
  for (auto& t : threads) t.join();
  for (int t = 0; t < 4; ++t) {
    auto e = events.Latest("job" + std::to_string(t), 0);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->snapshot["i"], 999);
    EXPECT_LE(e->seq, 4000u);
  }
  EXPECT_FALSE(events.epoch().empty());
}

}  // namespace
}  // namespace utcell::api
