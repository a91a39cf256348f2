// Shared by the C API tests (tests/test_capi_*.cpp).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <random>
#include <thread>
#include <vector>

#include "runtime/pdeanim.h"
#include "tests/reference_poses.h"

namespace pdeanim::capi_fixtures {

// Three threads evaluate `per_thread` random times each through one handle (seeds 1, 2,
// 3); returns how many evaluations failed or differed from `full` (the reference poses,
// computed first on this thread: the reference holds frames and is not for concurrent use).
inline int concurrentMismatches(pdeanim_decoder* d, const ReferencePoses& full, int per_thread) {
  const size_t n = 3 * static_cast<size_t>(full.vertexCount());
  std::vector<std::vector<double>> times(3);
  std::vector<std::vector<float>> want(3);
  for (int seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(full.timeStart(), full.timeEnd());
    want[seed - 1].resize(per_thread * n);
    for (int i = 0; i < per_thread; ++i) {
      times[seed - 1].push_back(u(rng));
      if (!full.evaluate(times[seed - 1].back(), want[seed - 1].data() + i * n).ok()) return -1;
    }
  }
  std::atomic<int> mismatches{0};
  auto worker = [&](int seed) {
    std::vector<float> a(n);
    for (int i = 0; i < per_thread; ++i) {
      const float* b = want[seed - 1].data() + i * n;
      if (pdeanim_evaluate(d, times[seed - 1][i], a.data(), nullptr) != PDEANIM_OK ||
          !std::equal(a.begin(), a.end(), b))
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
