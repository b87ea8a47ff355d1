#include "server/workers/HttpThreads.h"

namespace towerscan::server {

HttpThreads::HttpThreads(std::size_t core, std::size_t spare) : limit_(core + spare) {
  const std::lock_guard lock(mutex_);
  for (std::size_t i = 0; i < core; ++i) {
    ++running_;
    threads_.emplace_back([this] { work(false); });
  }
}

HttpThreads::~HttpThreads() {
  shutdown();
}

void HttpThreads::enqueue(std::function<void()> fn) {
  {
    const std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(fn));
    // Every thread is serving a connection: one more, within the limit, rather than
    // leaving this connection to wait behind slow ones.
    if (idle_ < jobs_.size() && running_ < limit_ && !stopping_) {
      ++running_;
      ++spares_;
      // Detached: it ends on its own when idle; shutdown() waits for spares_ to reach 0.
      std::thread([this] { work(true); }).detach();
    }
  }
  ready_.notify_one();
}

void HttpThreads::shutdown() {
  std::vector<std::thread> threads;
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    threads.swap(threads_);
  }
  ready_.notify_all();
  for (auto& thread : threads) {
    if (thread.joinable()) thread.join();
  }
  std::unique_lock lock(mutex_);
  spares_done_.wait(lock, [this] { return spares_ == 0; });
}

void HttpThreads::work(bool spare) {
  std::unique_lock lock(mutex_);
  for (;;) {
    ++idle_;
    const bool woken =
        spare ? ready_.wait_for(lock, kSpareIdle, [this] { return stopping_ || !jobs_.empty(); })
              : (ready_.wait(lock, [this] { return stopping_ || !jobs_.empty(); }), true);
    --idle_;
    if (jobs_.empty() && (stopping_ || !woken)) break;
    auto job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    job();
    lock.lock();
  }
  --running_;
  if (spare && --spares_ == 0) spares_done_.notify_all();
}

}  // namespace towerscan::server
