// The format's "Q_Rans" and "Motion_Rans" class frequencies (spec §8.15, §8.11:
// spec/q_class_frequencies.inc, spec/motion_class_frequencies.inc), trained from finished
// files: every term segment's q residuals (or, --motion, the 'MOTN' residuals) with their
// contexts as the writer codes them, counted per context and class symbol (countQClasses,
// countMotionClasses), smoothed towards the context's parent (q: the pair (A, B) over all
// j; motion: the classes (A, D) over kind and predictor) and then towards the whole count,
// normalised to 4096 with every symbol >= 1.
//   build-research/bin/pdeanim_q_table_train [--motion] [--out FILE.inc] [--alpha A] FILE.pdeanim...
// Prints per input file the ideal bits of its class symbols under the table from all files
// and under the table from the files of all *other* scenes (leave-one-scene-out: what a
// scene the table was not trained on pays; a scene is the name up to its last '_'), and
// their ratio; with --motion also the raw bits, the leave-one-scene-out estimate of the
// stream's bytes and the bytes of the range-coded "Motion_Stream" of the same knots.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"

using namespace pdeanim;
using Counts = std::vector<std::array<uint64_t, kQClassSymbols>>;
using Table = std::vector<std::array<uint16_t, kQClassSymbols>>;

namespace {

// parent: contexts c and c' share a parent when c % parent == c' % parent (q: the pair
// (A, B) over all j, 64; motion: the classes (a, d) over kind and predictor, 100).
Table tableFrom(const Counts& cnt, double alpha, int parent = 64) {
  const int contexts = static_cast<int>(cnt.size());
  // parents, then everything
  std::vector<std::array<double, kQClassSymbols>> pair(parent);
  std::array<double, kQClassSymbols> all{};
  for (auto& p : pair) p.fill(0);
  for (int c = 0; c < contexts; ++c)
    for (int s = 0; s < kQClassSymbols; ++s) {
      pair[c % parent][s] += static_cast<double>(cnt[c][s]);
      all[s] += static_cast<double>(cnt[c][s]);
    }
  auto dist = [](const std::array<double, kQClassSymbols>& a) {
    double t = 0;
    for (double x : a) t += x;
    std::array<double, kQClassSymbols> d{};
    for (int s = 0; s < kQClassSymbols; ++s) d[s] = t > 0 ? a[s] / t : 1.0 / kQClassSymbols;
    return d;
  };
  const auto all_d = dist(all);
  Table t(contexts);
  for (int c = 0; c < contexts; ++c) {
    std::array<double, kQClassSymbols> pp = pair[c % parent];
    for (int s = 0; s < kQClassSymbols; ++s) pp[s] += alpha * all_d[s];
    const auto pd = dist(pp);
    std::array<double, kQClassSymbols> w{};
    double tot = 0;
    for (int s = 0; s < kQClassSymbols; ++s) tot += (w[s] = static_cast<double>(cnt[c][s]) + alpha * pd[s]);
    // every symbol >= 1; the rest of 4096 in proportion, the rounding fixed on the largest
    const uint32_t spare = (1u << kQRansProbBits) - kQClassSymbols;
    uint32_t sum = 0;
    int big = 0;
    for (int s = 0; s < kQClassSymbols; ++s) {
      t[c][s] = static_cast<uint16_t>(1 + std::floor(spare * w[s] / tot));
      sum += t[c][s];
      if (t[c][s] > t[c][big]) big = s;
    }
    t[c][big] = static_cast<uint16_t>(t[c][big] + ((1u << kQRansProbBits) - sum));
  }
  return t;
}

// A file's scene: its name without the directory and from the last '_' (scene_bound.pdeanim).
std::string scene(const char* path) {
  std::string n = path;
  const size_t slash = n.find_last_of('/');
  if (slash != std::string::npos) n = n.substr(slash + 1);
  const size_t us = n.find_last_of('_');
  return us == std::string::npos ? n : n.substr(0, us);
}

double idealBits(const Counts& cnt, const Table& t) {
  double b = 0;
  for (size_t c = 0; c < cnt.size(); ++c)
    for (int s = 0; s < kQClassSymbols; ++s)
      if (cnt[c][s]) b += static_cast<double>(cnt[c][s]) * -std::log2(t[c][s] / 4096.0);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  const char* out_path = nullptr;
  double alpha = 8;
  bool motion = false;
  std::vector<const char*> files;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out_path = argv[++i];
    else if (!std::strcmp(argv[i], "--alpha") && i + 1 < argc) alpha = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--motion")) motion = true;
    else files.push_back(argv[i]);
  }
  const int contexts = motion ? kMotionContextCount : kQContextCount, parent = motion ? 100 : 64;
  std::vector<Counts> per_file;
  std::vector<uint64_t> raw_bits(files.size(), 0), coded_bytes(files.size(), 0);
  Counts total(contexts);
  for (auto& a : total) a.fill(0);
  for (size_t f = 0; f < files.size(); ++f) {
    const char* path = files[f];
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    Encoded e;
    const Status st = readEncoded(bytes.data(), bytes.size(), &e);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", path, st.message().c_str());
      return 1;
    }
    Counts c(contexts);
    for (auto& a : c) a.fill(0);
    if (motion) {
      if (!e.motion.empty()) {
        countMotionClasses(e.motion, &c, &raw_bits[f]);
        std::vector<uint8_t> stream;
        encodeMotionStream(e.motion, &stream);
        coded_bytes[f] = stream.size();
      }
    } else {
      for (const Segment& s : e.segments) {
        if (s.grid) continue;
        const std::vector<int64_t> pred = hermitePredictors(s);
        countQClasses(qResiduals(s, pred), qTermInfo(s, pred), &c);
      }
    }
    for (int k = 0; k < contexts; ++k)
      for (int s = 0; s < kQClassSymbols; ++s) total[k][s] += c[k][s];
    per_file.push_back(std::move(c));
  }
  const Table pooled = tableFrom(total, alpha, parent);
  std::printf("file\tvalues\tbits_pooled\tbits_loo\tloo_over_pooled%s\n",
              motion ? "\traw_bits\tstatic_loo_bytes\tmotion_stream_bytes\tstatic_over_stream" : "");
  double sum_p = 0, sum_l = 0;
  for (size_t f = 0; f < files.size(); ++f) {
    // leave the scene out: every input whose name up to its last '_' is this one's
    Counts rest = total;
    uint64_t values = 0;
    for (size_t g = 0; g < files.size(); ++g) {
      if (scene(files[g]) != scene(files[f])) continue;
      for (int k = 0; k < contexts; ++k)
        for (int s = 0; s < kQClassSymbols; ++s) {
          rest[k][s] -= per_file[g][k][s];
          if (g == f) values += per_file[f][k][s];
        }
    }
    const double bp = idealBits(per_file[f], pooled), bl = idealBits(per_file[f], tableFrom(rest, alpha, parent));
    sum_p += bp;
    sum_l += bl;
    std::printf("%s\t%llu\t%.0f\t%.0f\t%.4f", files[f], static_cast<unsigned long long>(values), bp, bl,
                bp > 0 ? bl / bp : 1.0);
    if (motion) {
      const double est = (bl + static_cast<double>(raw_bits[f])) / 8;
      std::printf("\t%llu\t%.0f\t%llu\t%.4f", static_cast<unsigned long long>(raw_bits[f]), est,
                  static_cast<unsigned long long>(coded_bytes[f]), coded_bytes[f] ? est / coded_bytes[f] : 1.0);
    }
    std::printf("\n");
  }
  std::printf("all\t-\t%.0f\t%.0f\t%.4f\n", sum_p, sum_l, sum_p > 0 ? sum_l / sum_p : 1.0);
  if (out_path) {
    std::FILE* o = std::fopen(out_path, "w");
    if (!o) return 1;
    if (motion)
      std::fprintf(o,
                   "// \"Motion_Rans\" class frequencies (spec/pdeanim-format.md §8.11): one row per Motion_Context\n"
                   "// 0..799, the frequencies of class symbols 0..15, each >= 1, summing to 4096. Normative.\n");
    else
      std::fprintf(o,
                   "// \"Q_Rans\" class frequencies (spec/pdeanim-format.md §8.15): one row per Q_Context 0..511,\n"
                   "// the frequencies of class symbols 0..15, each >= 1, summing to 4096. Normative.\n");
    for (int c = 0; c < contexts; ++c) {
      std::fprintf(o, "{");
      for (int s = 0; s < kQClassSymbols; ++s) std::fprintf(o, "%s%u", s ? ", " : "", pooled[c][s]);
      std::fprintf(o, "},\n");
    }
    std::fclose(o);
  }
  return 0;
}
