// Segment and motion load speed A/B between builds (research/README.md, "Segment load
// speed"): per file, the microseconds of RandomAccessReader::loadSegment of every segment
// (its chunk inflated, range decoded, validated) and of loadMotionKnots, each the best of
// --reps rounds timed by this thread's CPU time (other jobs on the shared machine count
// less than with wall time), and a hash of every decoded value: two builds that print the
// same hash decoded the same segments and knots.
//
//   pdeanim_load_bench [--reps N] [--scratch] FILE.pdeanim... > rows.tsv
// --scratch: every load reuses one DecodeScratch (as a caller that keeps one does); else
// each load makes its own. (A build before DecodeScratch compiles with
// -DPDEANIM_LOAD_BENCH_NO_SCRATCH and ignores --scratch.)
// Columns: file, segments, model (non-grid segments), sum_us (every segment once), median_us,
// worst_us (the slowest segment), motn_us, hash.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "format/pdeanim_format.h"

namespace {

double threadSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const unsigned char* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
};

void hashSegment(const pdeanim::Segment& s, Fnv* f) {
  f->add(&s.t0, sizeof s.t0);
  f->add(&s.t1, sizeof s.t1);
  f->add(s.term_offsets.data(), s.term_offsets.size() * sizeof(uint32_t));
  for (const pdeanim::Term& t : s.terms) {
    f->add(&t.basis, sizeof t.basis);
    f->add(&t.time, sizeof t.time);
    f->add(&t.m, sizeof t.m);
    f->add(&t.step_exp, sizeof t.step_exp);
    f->add(t.q.data(), sizeof t.q);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pdeanim;
  int reps = 5, status = 0;
  bool use_scratch = false;
#ifndef PDEANIM_LOAD_BENCH_NO_SCRATCH
  DecodeScratch scratch;
#endif
  (void)use_scratch;
  std::printf("file\tsegments\tmodel\tsum_us\tmedian_us\tworst_us\tmotn_us\thash\n");
  for (int f = 1; f < argc; ++f) {
    if (!std::strcmp(argv[f], "--reps") && f + 1 < argc) {
      reps = std::atoi(argv[++f]);
      continue;
    }
    if (!std::strcmp(argv[f], "--scratch")) {
      use_scratch = true;
      continue;
    }
    std::vector<uint8_t> bytes;
    RandomAccessReader r;
    Status st = readFile(argv[f], &bytes);
    if (st.ok()) st = r.open(bytes.data(), bytes.size());
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[f], st.toString().c_str());
      status = 1;
      continue;
    }
    const size_t n = r.segmentCount();
    std::vector<double> best(n, 1e30);
    double best_motn = 1e30;
    Fnv hash;
    bool has_motn = true;
    for (int rep = 0; rep < reps; ++rep) {
      for (size_t i = 0; i < n; ++i) {
        if (r.segmentIsGrid(i)) continue;
        Segment s;
        const double t0 = threadSeconds();
#ifndef PDEANIM_LOAD_BENCH_NO_SCRATCH
        st = use_scratch ? r.loadSegment(i, &s, &scratch) : r.loadSegment(i, &s);
#else
        st = r.loadSegment(i, &s);
#endif
        best[i] = std::min(best[i], threadSeconds() - t0);
        if (!st.ok()) {
          std::fprintf(stderr, "%s: segment %zu: %s\n", argv[f], i, st.toString().c_str());
          return 1;
        }
        if (rep == 0) hashSegment(s, &hash);
      }
      if (has_motn) {
        Motion m;
        const double t0 = threadSeconds();
#ifndef PDEANIM_LOAD_BENCH_NO_SCRATCH
        st = use_scratch ? r.loadMotionKnots(&m, &scratch) : r.loadMotionKnots(&m);
#else
        st = r.loadMotionKnots(&m);
#endif
        best_motn = std::min(best_motn, threadSeconds() - t0);
        if (st.code() == ErrorCode::NotAvailable) {
          has_motn = false;
        } else if (!st.ok()) {
          std::fprintf(stderr, "%s: MOTN: %s\n", argv[f], st.toString().c_str());
          return 1;
        } else if (rep == 0) {
          hash.add(m.rot.data(), m.rot.size() * sizeof(int32_t));
          hash.add(m.trans.data(), m.trans.size() * sizeof(int32_t));
        }
      }
    }
    std::vector<double> model;
    for (size_t i = 0; i < n; ++i)
      if (!r.segmentIsGrid(i)) model.push_back(best[i] * 1e6);
    std::sort(model.begin(), model.end());
    double sum = 0;
    for (double v : model) sum += v;
    const std::string name = std::string(argv[f]).substr(std::string(argv[f]).find_last_of('/') + 1);
    std::printf("%s\t%zu\t%zu\t%.1f\t%.1f\t%.1f\t%.1f\t%016llx\n", name.c_str(), n, model.size(), sum,
                model.empty() ? 0.0 : model[model.size() / 2], model.empty() ? 0.0 : model.back(),
                has_motn ? best_motn * 1e6 : 0.0, static_cast<unsigned long long>(hash.h));
  }
  return status;
}
