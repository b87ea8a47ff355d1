#include "server/workers/HttpThreads.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace towerscan::server {
namespace {

using namespace std::chrono_literals;

// Waits up to 5 s for `value` to reach `expected`.
bool reaches(const std::atomic<int>& value, int expected) {
  for (int i = 0; i < 500 && value.load() != expected; ++i) std::this_thread::sleep_for(10ms);
  return value.load() == expected;
}

TEST(HttpThreads, BusyCoreThreadsGetSpareOnesUpToTheLimit) {
  HttpThreads pool(1, 2);
  std::atomic<int> running{0};
  std::atomic<bool> release{false};
  const auto hold = [&] {
    ++running;
    while (!release) std::this_thread::sleep_for(1ms);
    --running;
  };
  for (int i = 0; i < 4; ++i) pool.enqueue(hold);
  // One core and two spare threads hold three connections; the fourth waits.
  EXPECT_TRUE(reaches(running, 3));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(running.load(), 3);
  release = true;
  EXPECT_TRUE(reaches(running, 0));
  pool.shutdown();
}

TEST(HttpThreads, ShutdownRunsWhatIsQueuedAndJoins) {
  std::atomic<int> done{0};
  {
    HttpThreads pool(1, 0);
    for (int i = 0; i < 3; ++i) pool.enqueue([&] { ++done; });
  }
  EXPECT_EQ(done.load(), 3);
}

}  // namespace
}  // namespace towerscan::server
