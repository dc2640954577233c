// ThreadSanitizer cannot see TBB's fork and join: Debian's libtbb is not
// instrumented, so every write a worker makes and the caller reads after
// parallel_for returns looks like a race. These annotations state exactly the
// order TBB guarantees (the caller's writes before the loop happen before each
// body; each body happens before the caller continues), so what TSan still
// reports in umbra's code is a real race. No-ops in every other build.
#pragma once

#ifdef __SANITIZE_THREAD__
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace umbra {

// One per parallel loop, on the caller's stack (so unrelated loops get no
// edges between them): fork() before the loop, a Task in each body, join()
// after the loop.
struct TsanLoop {
  char fork_token = 0, join_token = 0;
#ifdef __SANITIZE_THREAD__
  void fork() { __tsan_release(&fork_token); }
  void join() { __tsan_acquire(&join_token); }
  struct Task {
    TsanLoop& loop;
    explicit Task(TsanLoop& l) : loop(l) { __tsan_acquire(&loop.fork_token); }
    ~Task() { __tsan_release(&loop.join_token); }
  };
#else
  void fork() {}
  void join() {}
  struct Task {
    explicit Task(TsanLoop&) {}
  };
#endif
};

}  // namespace umbra
