#pragma once
// A tiny persistent thread pool: run(n, fn) calls fn(begin, end) on chunks of
// [0, n) from all workers plus the caller and returns when all are done.
#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace stride::dp {

class Pool {
 public:
  explicit Pool(int threads) {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    n_ = threads;
    for (int i = 1; i < n_; ++i) workers_.emplace_back([this] { loop(); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
      ++gen_;
    }
    cv_.notify_all();
    for (auto& t : workers_) t.join();
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;
  [[nodiscard]] int size() const { return n_; }

  /// fn(begin, end) over [0, n) in chunks of `grain`.
  void run(long n, const std::function<void(long, long)>& fn, long grain = 0) {
    if (n <= 0) return;
    if (grain <= 0) grain = std::max(1L, n / (8L * n_));
    if (n_ == 1 || n <= grain) {
      fn(0, n);
      return;
    }
    {
      std::lock_guard<std::mutex> l(m_);
      fn_ = &fn;
      total_ = n;
      grain_ = grain;
      next_.store(0);
      active_ = n_ - 1;
      ++gen_;
    }
    cv_.notify_all();
    work();
    std::unique_lock<std::mutex> l(m_);
    done_cv_.wait(l, [this] { return active_ == 0; });
    fn_ = nullptr;
  }

 private:
  void work() {
    for (;;) {
      const long b = next_.fetch_add(grain_);
      if (b >= total_) break;
      (*fn_)(b, std::min(total_, b + grain_));
    }
  }
  void loop() {
    long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> l(m_);
        cv_.wait(l, [&] { return gen_ != seen; });
        seen = gen_;
        if (stop_) return;
      }
      work();
      {
        std::lock_guard<std::mutex> l(m_);
        if (--active_ == 0) done_cv_.notify_all();
      }
    }
  }
  int n_ = 1;
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable cv_, done_cv_;
  const std::function<void(long, long)>* fn_ = nullptr;
  std::atomic<long> next_{0};
  long total_ = 0, grain_ = 1, gen_ = 0;
  int active_ = 0;
  bool stop_ = false;
};

}  // namespace stride::dp
