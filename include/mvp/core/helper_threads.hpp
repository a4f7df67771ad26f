#pragma once
// HelperThreads: a fixed set of helper threads that run one job at a time together with the
// caller, for the sub-millisecond steps of one sweep (VirtualPointGenerator with
// GeneratorConfig::threads > 1). Starting a thread costs tens of microseconds and allocates;
// waking a parked one costs a futex wake, and a job allocates nothing.
//
//   HelperThreads pool(2);                 // 2 helpers: jobs run on 3 threads
//   pool.run([&](std::size_t t) { ... });  // t = 0 on the caller, 1..2 on the helpers;
//                                          // returns when all three have returned
//
// An exception thrown by any part is caught on its thread; once every part has returned, run()
// rethrows the one of the lowest t. The helpers park (std::atomic::wait) between jobs and are
// joined by the destructor. One job at a time: run() is not reentrant and not thread-safe.
#include <atomic>
#include <cstddef>
#include <exception>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

namespace mvp {

class HelperThreads {
 public:
  explicit HelperThreads(std::size_t helpers) : errors_(helpers + 1) {
    threads_.reserve(helpers);
    for (std::size_t t = 1; t <= helpers; ++t) threads_.emplace_back([this, t] { loop(t); });
  }
  HelperThreads(const HelperThreads&) = delete;
  HelperThreads& operator=(const HelperThreads&) = delete;
  ~HelperThreads() {
    stop_.store(true, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  std::size_t helpers() const { return threads_.size(); }
  // Threads a job runs on: the helpers and the caller.
  std::size_t threads() const { return threads_.size() + 1; }

  template <class F>
  void run(F&& part) {
    job_ = [](void* f, std::size_t t) { (*static_cast<std::remove_reference_t<F>*>(f))(t); };
    job_arg_ = static_cast<void*>(std::addressof(part));
    for (std::exception_ptr& e : errors_) e = nullptr;
    busy_.store(threads_.size(), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    generation_.notify_all();
    run_part(0);
    for (std::size_t b; (b = busy_.load(std::memory_order_acquire)) != 0;)
      busy_.wait(b, std::memory_order_acquire);
    for (std::exception_ptr& e : errors_)
      if (e) std::rethrow_exception(e);
  }

 private:
  void run_part(std::size_t t) {
    try {
      job_(job_arg_, t);
    } catch (...) {
      errors_[t] = std::current_exception();
    }
  }

  void loop(std::size_t t) {
    std::size_t seen = 0;
    for (;;) {
      std::size_t g;
      while ((g = generation_.load(std::memory_order_acquire)) == seen)
        generation_.wait(g, std::memory_order_acquire);
      seen = g;
      if (stop_.load(std::memory_order_relaxed)) return;
      run_part(t);
      if (busy_.fetch_sub(1, std::memory_order_acq_rel) == 1) busy_.notify_one();
    }
  }

  void (*job_)(void*, std::size_t) = nullptr;
  void* job_arg_ = nullptr;
  std::vector<std::exception_ptr> errors_;  // per part
  std::atomic<std::size_t> generation_{0};  // bumped once per job (and to stop)
  std::atomic<std::size_t> busy_{0};        // helpers still running the current job
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;  // last: started after the state above exists
};

// A one-shot barrier for the parts of one HelperThreads job (std::barrier allocates).
class PartBarrier {
 public:
  explicit PartBarrier(std::size_t parts) : parts_(parts) {}
  void arrive_and_wait() {
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == parts_) {
      arrived_.notify_all();
      return;
    }
    for (std::size_t a; (a = arrived_.load(std::memory_order_acquire)) < parts_;)
      arrived_.wait(a, std::memory_order_acquire);
  }

 private:
  std::size_t parts_;
  std::atomic<std::size_t> arrived_{0};
};

}  // namespace mvp
