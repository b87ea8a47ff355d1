#pragma once
/// The HTTP connection threads. httplib gives each connection a thread for its whole life,
/// headers, keep-alive idling and all, so with a fixed pool a few clients that drip their
/// headers (or sit idle on keep-alive) take every thread and /healthz stops answering. This
/// pool keeps `core` threads and, when every one is busy, starts more, up to `core + spare`;
/// a spare thread ends after kSpareIdle without a connection.

#include <httplib.h>

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace towerscan::server {

class HttpThreads : public httplib::TaskQueue {
 public:
  /// How long a spare thread waits for another connection before it ends.
  static constexpr std::chrono::seconds kSpareIdle{5};

  HttpThreads(std::size_t core, std::size_t spare);
  ~HttpThreads() override;
  HttpThreads(const HttpThreads&) = delete;
  HttpThreads& operator=(const HttpThreads&) = delete;

  void enqueue(std::function<void()> fn) override;
  /// Lets the queued connections finish and joins every thread.
  void shutdown() override;

 private:
  void work(bool spare);

  std::size_t limit_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::condition_variable spares_done_;
  std::deque<std::function<void()>> jobs_;
  std::vector<std::thread> threads_;
  std::size_t running_ = 0;  ///< threads alive (core and spare)
  std::size_t idle_ = 0;     ///< threads waiting for a connection
  std::size_t spares_ = 0;   ///< spare threads alive
  bool stopping_ = false;
};

}  // namespace towerscan::server
