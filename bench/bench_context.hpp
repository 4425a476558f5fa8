// One Vulkan context per benchmark process (device from RATBODY_DEVICE, else the best).
#pragma once
#include <benchmark/benchmark.h>
#include <time.h>

#include <memory>
#include <string>

#include "ratbody/backend.hpp"
#include "ratbody/gpu/context.hpp"

namespace ratbody::bench {

inline std::shared_ptr<gpu::Context> context() {
  static auto ctx = std::make_shared<gpu::Context>();
  return ctx;
}

inline std::unique_ptr<Backend> backend(const std::string& name) {
  return make_backend(name, name == "vk" ? context() : nullptr);
}

// CPU seconds of all the process's threads (lavapipe's workers included): steadier than wall time on a loaded VM.
inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Elements per second of wall time, for the kernels' throughput rows.
inline void rate(benchmark::State& state, double elements) {
  state.counters["Gelem/s"] = benchmark::Counter(elements * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace ratbody::bench
