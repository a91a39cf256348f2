// Evaluator speed A/B (research/README.md, "Evaluator speed"): per file, the
// microseconds of one Evaluator::evaluate of every vertex at random t (the best of 5
// rounds, each timed by this thread's CPU time, so that other jobs on a shared machine
// count less than with wall time), and a hash of the positions at 64 fixed random times:
// two builds that print the same hash decode those times to the same bits.
//
//   pdeanim_eval_bench [-s SECONDS] FILE.pdeanim...
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "runtime/evaluate.h"
#include "format/pdeanim_format.h"

namespace {

double threadSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pdeanim;
  double seconds = 0.5;
  int status = 0;
  for (int f = 1; f < argc; ++f) {
    if (!std::strcmp(argv[f], "-s") && f + 1 < argc) {
      seconds = std::atof(argv[++f]);
      continue;
    }
    std::ifstream in(argv[f], std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Encoded e;
    Evaluator ev;
    Status s = readEncoded(bytes.data(), bytes.size(), &e);
    if (s.ok()) s = ev.init(e);
    if (!s.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[f], s.toString().c_str());
      status = 1;
      continue;
    }
    const uint32_t v = ev.vertexCount();
    std::vector<float> out(3 * static_cast<size_t>(v));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> pick(ev.timeStart(), ev.timeEnd());
    std::vector<double> times(1024);
    for (double& t : times) t = pick(rng);
    uint64_t hash = 1469598103934665603ull;  // FNV-1a over the bytes of the positions
    for (int i = 0; i < 64; ++i) {
      (void)ev.evaluate(times[i], out.data());
      const unsigned char* p = reinterpret_cast<const unsigned char*>(out.data());
      for (size_t k = 0; k < out.size() * sizeof(float); ++k) hash = (hash ^ p[k]) * 1099511628211ull;
    }
    size_t k = 0;
    double best = 1e30;
    for (int round = 0; round < 5; ++round) {
      const double t0 = threadSeconds();
      uint64_t calls = 0;
      double elapsed = 0;
      do {
        for (int j = 0; j < 16; ++j) (void)ev.evaluate(times[k++ & 1023], out.data());
        calls += 16;
        elapsed = threadSeconds() - t0;
      } while (elapsed < seconds / 5);
      if (elapsed / calls < best) best = elapsed / calls;
    }
    std::printf("%-48s V= %6u %9.2f us/eval %8.2f Mv/s hash %016llx\n", argv[f], v, best * 1e6, v / best / 1e6,
                static_cast<unsigned long long>(hash));
  }
  return status;
}
