// The reference kernels' threads: parallel_for hands out independent tasks to a small fixed pool.
// Results never depend on the split: every task writes its own outputs and computes them in the same
// order whichever thread runs it, so the bytes are the same for 1 thread or 8, run after run.
#pragma once
#include <cstddef>
#include <functional>

namespace ratbody::ref {

// Threads the reference kernels use (the caller included): RATBODY_REF_THREADS if set (1 = serial),
// otherwise the machine's hardware threads, at most 8.
unsigned threads();

// Runs fn(i) for every i < n, on up to threads() threads; returns when all are done. Runs serially when
// n < 2, when called from inside a task, or while another thread's parallel_for holds the pool.
void parallel_for(size_t n, const std::function<void(size_t)>& fn);

}  // namespace ratbody::ref
