// A persistent fork-join pool for the DEM's per-step loops: run(job) calls job(t) for
// t = 0 .. threads-1 (t = 0 on the calling thread) and returns when all are done. Threads
// spin briefly, then park, between phases: a step pays no thread creation and, while it
// runs, no sleeping wake-ups.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace granpipe::sim::dem {

class ForkJoin {
 public:
  explicit ForkJoin(int threads) : threads_(threads < 1 ? 1 : threads) {
    for (int t = 1; t < threads_; ++t) workers_.emplace_back([this, t] { loop(t); });
  }
  ForkJoin(const ForkJoin&) = delete;
  ForkJoin& operator=(const ForkJoin&) = delete;
  ~ForkJoin() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
      generation_.fetch_add(1, std::memory_order_release);
    }
    go_.notify_all();
    for (auto& w : workers_) w.join();
  }
  int threads() const { return threads_; }
  void run(const std::function<void(int)>& job) {
    if (threads_ == 1) return job(0);
    job_ = &job;
    pending_.store(threads_ - 1, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(m_);
      generation_.fetch_add(1, std::memory_order_release);  // publishes job_ and pending_
    }
    go_.notify_all();
    job(0);
    // Spin a while before sleeping: a phase of a step lasts tens to hundreds of
    // microseconds, and a futex wake-up on a VM costs about as much (measured: 2 threads gave
    // 1.09x over 1 on the paper's packing with wake-ups only).
    for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
      if (spin < kSpin) {
        pause();
        continue;
      }
      std::unique_lock<std::mutex> lock(m_);
      done_.wait(lock, [this] { return pending_.load(std::memory_order_acquire) == 0; });
      break;
    }
    job_ = nullptr;
  }

 private:
  /// About 200 us of spinning (a pause is 10-40 ns): longer than a step's gap between
  /// phases, also in a FIRE compaction, whose serial mixing and convergence test come between
  /// them (a quarter as much let the worker park there, and each wake-up cost the step a
  /// futex: 12.8 s against 12.2 s for 20,000 steps of the paper's packing); short enough that a
  /// pool left idle soon sleeps.
  static constexpr int kSpin = 16000;
  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }

  void loop(int t) {
    std::uint64_t seen = 0;
    while (true) {
      for (int spin = 0; spin < kSpin && generation_.load(std::memory_order_acquire) == seen;
           ++spin)
        pause();
      if (generation_.load(std::memory_order_acquire) == seen) {
        std::unique_lock<std::mutex> lock(m_);
        go_.wait(lock, [&] { return generation_.load(std::memory_order_acquire) != seen; });
      }
      seen = generation_.load(std::memory_order_acquire);
      {
        std::lock_guard<std::mutex> lock(m_);
        if (stop_) return;
      }
      (*job_)(t);
      if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        std::lock_guard<std::mutex> lock(m_);
        done_.notify_one();
      }
    }
  }

  int threads_;
  std::vector<std::thread> workers_;
  std::mutex m_;
  std::condition_variable go_, done_;
  const std::function<void(int)>* job_ = nullptr;
  std::atomic<int> pending_{0};
  std::atomic<std::uint64_t> generation_{0};
  bool stop_ = false;
};

}  // namespace granpipe::sim::dem
