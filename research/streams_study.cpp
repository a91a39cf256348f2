// Measures the 2.2 stream codings on existing .pdeanim files (the same decoded data, so
// only the coding differs): the 'MOTN' chunk as varints + zstd (2.0) and range coded with
// each context variant (format/motion_coding.h); the bytes each 'SEGM' term field takes
// after zstd (the chunk with that field left out, one at a time); and the file as this
// writer writes it with the 2.2 codings off (2.1) and on. Builds against commit e305649
// (the variants it measures are not in the product since), where this file is
// scripts/streams_study.cpp:
//
//   g++ -O2 -std=c++17 -I. scripts/streams_study.cpp build/format/libpdeanim_format.a -lzstd -lxxhash -o build/streams_study
//   build/streams_study FILE.pdeanim...
#include <zstd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/term_coding.h"
#include "format/validate.h"

using namespace pdeanim;

static size_t chunkBytes(ZSTD_CCtx* cctx, uint32_t type, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> chunk;
  appendChunk(&chunk, type, payload, 19, cctx);
  return chunk.size();
}

// The 'SEGM' payload (byte planes or Q_Stream, as given) without field `skip`
// (0 none, 1 Term_Counts, 2 Term_Basis, 3 Term_Time, 4 Term_M, 5 Term_Step).
static std::vector<uint8_t> segmentWithout(const Segment& s, QCoding coding, int skip) {
  std::vector<uint8_t> full, out;
  encodeSegment(s, coding, &full);
  size_t head = 24;
  for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i) head += varintSize(s.term_offsets[i + 1] - s.term_offsets[i]);
  for (const Term& t : s.terms) head += 2 + 4 * timeKindHasM(t.time) + timeKindHasCoefficients(t.time);
  putF64(&out, s.t0);
  putF64(&out, s.t1);
  putLE32(&out, s.frame_begin);
  putLE32(&out, s.frame_end);
  if (skip != 1)
    for (size_t i = 0; i + 1 < s.term_offsets.size(); ++i) putVarint(&out, s.term_offsets[i + 1] - s.term_offsets[i]);
  if (skip != 2)
    for (const Term& t : s.terms) putU8(&out, t.basis);
  if (skip != 3)
    for (const Term& t : s.terms) putU8(&out, static_cast<uint8_t>(t.time));
  if (skip != 4)
    for (const Term& t : s.terms)
      if (timeKindHasM(t.time)) putF32(&out, t.m);
  if (skip != 5)
    for (const Term& t : s.terms)
      if (timeKindHasCoefficients(t.time)) putU8(&out, static_cast<uint8_t>(t.step_exp));
  out.insert(out.end(), full.begin() + static_cast<std::ptrdiff_t>(head), full.end());
  return out;
}

static size_t fileBytes(const Encoded& e, bool v22) {
  WriteOptions o;
  if (!v22) {
    o.motn_coding = MotnCoding::Varints;
    o.segr_coding = SegrCoding::Never;
  }
  std::vector<uint8_t> out;
  if (!writeEncoded(e, o, &out).ok()) return 0;
  return out.size();
}

#include <cmath>
#include <map>
// Zero-order entropy (bytes) of a list of values.
static double entropyBytes(const std::vector<int64_t>& v) {
  std::map<int64_t, size_t> h;
  for (int64_t x : v) ++h[x];
  double bits = 0;
  for (auto& [k, c] : h) bits -= c * std::log2(double(c) / v.size());
  return bits / 8;
}
// Knot study: per curve x slot, the grid offsets of its basis-0 HermiteEnd knots; the
// entropy of the delta and of alternatives predicted from the previous curve.
static void knotStudy(const char* name, const Encoded& e) {
  std::vector<int64_t> d_plain, d_prevcurve, d_prevd, g_prevcurve;
  size_t knots = 0;
  for (const Segment& s : e.segments) {
    if (s.grid) continue;
    const uint32_t n = s.frame_end - s.frame_begin;
    std::vector<int64_t> prev_curve;
    for (size_t c = 0; 3 * c + 1 < s.term_offsets.size(); ++c) {
      std::vector<int64_t> g;
      for (uint32_t i = s.term_offsets[3 * c]; i < s.term_offsets[3 * c + 1]; ++i)
        if (s.terms[i].time == TimeKind::HermiteEnd && s.terms[i].basis == 0) g.push_back(std::llround(double(s.terms[i].m) * n));
      int64_t last = 0, lastd = 0;
      for (size_t j = 0; j < g.size(); ++j) {
        ++knots;
        const int64_t d = g[j] - last;
        d_plain.push_back(d);
        d_prevd.push_back(d - lastd);
        const int64_t pc = j < prev_curve.size() ? prev_curve[j] - (j ? prev_curve[j - 1] : 0) : lastd;
        d_prevcurve.push_back(d - pc);
        // Is g[j] one of the previous curve's knots?
        bool found = false;
        for (int64_t x : prev_curve) found |= x == g[j];
        g_prevcurve.push_back(found ? 0 : 1);
        last = g[j];
        lastd = d;
      }
      if (!g.empty()) prev_curve = g;
    }
  }
  std::printf("KNOTS %s knots %zu H(d) %.0f H(d-prevd) %.0f H(d-prevcurve_d) %.0f in_prev_curve %.3f\n", name, knots,
              entropyBytes(d_plain), entropyBytes(d_prevd), entropyBytes(d_prevcurve),
              1.0 - double(std::count(g_prevcurve.begin(), g_prevcurve.end(), 1)) / std::max<size_t>(1, knots));
}

int main(int argc, char** argv) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  for (int a = 1; a < argc; ++a) {
    std::vector<uint8_t> bytes;
    Encoded e;
    Status st = readFile(argv[a], &bytes);
    if (st.ok()) st = readEncoded(bytes.data(), bytes.size(), &e);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[a], st.toString().c_str());
      return 1;
    }
    const double vf = double(e.header.vertex_count) * e.header.frame_count;
    if (std::getenv("KNOTS")) {
      knotStudy(argv[a], e);
      continue;
    }
    if (const char* dir = std::getenv("REWRITE21")) {  // the same data as a 2.1 writer writes it
      WriteOptions o;
      o.motn_coding = MotnCoding::Varints;
      o.segr_coding = SegrCoding::Never;
      std::vector<uint8_t> out;
      std::string name = argv[a];
      name = std::string(dir) + "/" + name.substr(name.find_last_of('/') + 1);
      if (!writeEncoded(e, o, &out).ok() || !writeFileAtomic(name, out.data(), out.size()).ok()) return 1;
      continue;
    }
    if (!e.motion.empty()) {
      std::vector<uint8_t> p;
      encodeMotion(e.motion, MotionCoding::Varints, &p);
      std::printf("MOTN %s parts %u knots %u step %u varints_zstd %zu", argv[a], e.motion.part_count,
                  e.motion.knot_count, e.motion.knot_step, chunkBytes(cctx, kChunkMotn, p));
      for (int v = 0; v < kMotionVariantCount; ++v) {
        p.clear();
        encodeMotion(e.motion, MotionCoding::Stream, &p, v);
        std::printf(" v%d %zu", v, chunkBytes(cctx, kChunkMotn, p));
      }
      std::printf("\n");
    }
    // Term fields: the writer's q coding per chunk, each field left out in turn.
    size_t full = 0, without[6] = {}, terms = 0, segments = 0, segr = 0, segr_raw = 0, segr_fields = 0, per_field[10] = {};
    for (const Segment& s : e.segments) {
      if (s.grid) continue;
      ++segments;
      terms += s.terms.size();
      const size_t planes = chunkBytes(cctx, kChunkSegm, segmentWithout(s, QCoding::Planes, 0));
      const size_t coded = chunkBytes(cctx, kChunkSegm, segmentWithout(s, QCoding::Coded, 0));
      const QCoding q = coded < planes ? QCoding::Coded : QCoding::Planes;
      full += coded < planes ? coded : planes;
      for (int f = 1; f <= 5; ++f) without[f] += chunkBytes(cctx, kChunkSegm, segmentWithout(s, q, f));
      std::vector<uint8_t> r;
      encodeSegmentStream(s, &r);
      segr += chunkBytes(cctx, kChunkSegr, r);
      segr_raw += r.size() + 20;
      Segment z = s;  // the fields' share: the same segment with every q 0
      for (Term& t : z.terms) t.q = {};
      r.clear();
      encodeSegmentStream(z, &r);
      segr_fields += r.size();
      for (int f = 0; f < 10; ++f) per_field[f] += segmentStreamFieldBytes(s, f);
    }
    std::printf("FIELDS %s segments %zu terms %zu segm %zu segr %zu segr_unzstd %zu segr_fields_raw %zu counts %zd basis %zd time %zd m %zd step %zd\n", argv[a],
                segments, terms, full, segr, segr_raw, segr_fields, ssize_t(full - without[1]), ssize_t(full - without[2]),
                ssize_t(full - without[3]), ssize_t(full - without[4]), ssize_t(full - without[5]));
    std::printf("SEGR_FIELDS %s basis %zu time %zu m_ref %zu m_piece %zu m_value %zu knot_delta %zu knot_res %zu step %zu counts %zu q %zu\n",
                argv[a], per_field[0], per_field[1], per_field[2], per_field[3], per_field[4], per_field[5], per_field[6],
                per_field[7], per_field[8], per_field[9]);
    const size_t f21 = fileBytes(e, false), f22 = fileBytes(e, true);
    std::printf("FILE %s bytes %zu v21 %zu v22 %zu bpvf21 %.4f bpvf22 %.4f saving %.2f%%\n", argv[a], bytes.size(), f21,
                f22, 8.0 * f21 / vf, 8.0 * f22 / vf, 100.0 * (1.0 - double(f22) / double(f21)));
  }
  ZSTD_freeCCtx(cctx);
  return 0;
}
