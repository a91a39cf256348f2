// Shared by the C API tests (tests/test_capi_*.cpp).
#pragma once

#include <atomic>
#include <cstddef>
#include <random>
#include <thread>
#include <vector>

#include "runtime/evaluate.h"
#include "runtime/pdeanim.h"

namespace pdeanim::capi_fixtures {

// Three threads evaluate `per_thread` random times each through one handle (seeds 1, 2,
// 3); returns how many evaluations failed or differed from `full`, the whole-file Evaluator.
inline int concurrentMismatches(pdeanim_decoder* d, const Evaluator& full, int per_thread) {
  std::atomic<int> mismatches{0};
  auto worker = [&](int seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(full.timeStart(), full.timeEnd());
    std::vector<float> a(3 * static_cast<size_t>(full.vertexCount())), b(a.size());
    for (int i = 0; i < per_thread; ++i) {
      const double t = u(rng);
      if (pdeanim_evaluate(d, t, a.data(), nullptr) != PDEANIM_OK || !full.evaluate(t, b.data()).ok() || a != b)
        ++mismatches;
    }
  };
  std::thread t1(worker, 1), t2(worker, 2), t3(worker, 3);
  t1.join();
  t2.join();
  t3.join();
  return mismatches.load();
}

}  // namespace pdeanim::capi_fixtures
