#include "kernels_ref/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ratbody::ref {
namespace {

thread_local bool in_task = false;

// Workers sleep on a condition variable (no spinning: the machine is shared with lavapipe and others).
// A job is a task count and a function; workers and the caller take task numbers from one counter.
class Pool {
 public:
  explicit Pool(unsigned n) {
    for (unsigned i = 1; i < n; ++i) workers_.emplace_back([this] { work(); });
  }
  ~Pool() {
    {
      std::lock_guard lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }

  // False when another thread's job holds the pool (the caller then runs its tasks itself). The caller
  // takes tasks too; once none are left it closes the job (a worker that wakes later leaves it alone) and
  // waits only for the workers that joined it. So a worker that the scheduler keeps off the CPU (a loaded
  // machine) never holds up the caller.
  bool run(size_t n, const std::function<void(size_t)>& fn) {
    std::unique_lock busy(busy_, std::try_to_lock);
    if (!busy.owns_lock()) return false;
    {
      std::lock_guard lock(m_);
      fn_ = &fn;
      n_ = n;
      next_ = 0;
      active_ = 0;
      open_ = true;
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    take_tasks(fn, n);
    {
      std::lock_guard lock(m_);
      open_ = false;
    }
    // The workers that joined finish their last tasks about now: poll briefly before sleeping.
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
    for (int i = 0; active_.load(std::memory_order_acquire) != 0; ++i) {
#if defined(__x86_64__)
      __builtin_ia32_pause();
#endif
      if (i % 64 == 63 && std::chrono::steady_clock::now() > until) break;
    }
    std::unique_lock lock(m_);
    done_.wait(lock, [&] { return active_ == 0; });
    if (error_) std::rethrow_exception(error_);
    return true;
  }

 private:
  void work() {
    uint64_t seen = 0;
    for (;;) {
      // Operations come back to back: poll for the next job for a short while (about 0.2 ms) before
      // sleeping, so that the worker is there when it comes (waking a sleeper costs tens of microseconds, and
      // on a loaded machine the caller would often finish alone first).
      const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(200);
      for (int i = 0; generation_.load(std::memory_order_acquire) == seen; ++i) {
#if defined(__x86_64__)
        __builtin_ia32_pause();
#endif
        if (i % 64 == 63 && std::chrono::steady_clock::now() > until) break;
      }
      const std::function<void(size_t)>* fn;
      size_t n;
      {
        std::unique_lock lock(m_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (!open_) continue;
        fn = fn_;
        n = n_;
        ++active_;
      }
      take_tasks(*fn, n);
      std::lock_guard lock(m_);
      if (--active_ == 0) done_.notify_all();
    }
  }

  void take_tasks(const std::function<void(size_t)>& fn, size_t n) {
    in_task = true;
    for (size_t i; (i = next_.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard lock(m_);
        if (!error_) error_ = std::current_exception();
      }
    }
    in_task = false;
  }

  std::vector<std::thread> workers_;
  std::mutex busy_, m_;
  std::condition_variable wake_, done_;
  const std::function<void(size_t)>* fn_ = nullptr;
  std::atomic<size_t> next_{0};
  size_t n_ = 0;
  std::atomic<size_t> active_{0};
  bool open_ = false;
  std::atomic<uint64_t> generation_{0};
  bool stop_ = false;
  std::exception_ptr error_;
};

Pool& pool() {
  static Pool p(threads());
  return p;
}

}  // namespace

unsigned threads() {
  static const unsigned n = [] {
    if (const char* s = std::getenv("RATBODY_REF_THREADS")) {
      const int v = std::atoi(s);
      if (v >= 1) return unsigned(std::min(v, 64));
    }
    return std::clamp(std::thread::hardware_concurrency(), 1u, 8u);
  }();
  return n;
}

void parallel_for(size_t n, const std::function<void(size_t)>& fn) {
  if (n >= 2 && threads() > 1 && !in_task && pool().run(n, fn)) return;
  for (size_t i = 0; i < n; ++i) fn(i);
}

}  // namespace ratbody::ref
