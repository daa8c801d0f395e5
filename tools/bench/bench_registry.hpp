#pragma once
// backdrive-bench registers its benchmarks at run time (they load robot files,
// which can fail with a clear error): each bench_*.cpp holds a Registrar whose
// function main() calls after Google Benchmark has read its flags.
#include "bench_common.hpp"

#include <benchmark/benchmark.h>

#include <functional>
#include <vector>

namespace backdrive::bench {

inline std::vector<std::function<void()>>& registrations() {
  static std::vector<std::function<void()>> r;
  return r;
}

struct Registrar {
  explicit Registrar(std::function<void()> f) { registrations().push_back(std::move(f)); }
};

}  // namespace backdrive::bench
