// Measures the 'SEGM' q coding of existing .pdeanim files: for each file, the bytes of
// its 'SEGM', 'SEGG' and 'MOTN' chunks, and what the 'SEGM' chunks take with byte
// planes + zstd (the 2.0 coding) and with the range coder of each context variant
// (format/q_coding.h), the writer keeping the smaller chunk. Prints one line per file
// and per variant: file bytes and bpvf (bits per vertex per frame) with that choice.
// Builds against commit e305649 (the variants it measures are not in the product since),
// where this file is scripts/q_study.cpp:
//
//   g++ -O2 -std=c++17 -I. scripts/q_study.cpp build/format/libpdeanim_format.a -lzstd -lxxhash -o build/q_study
//   build/q_study FILE.pdeanim...
//   REWRITE=DIR build/q_study FILE.pdeanim...   (also writes each file with this writer to DIR)
//   READTIME=1 build/q_study FILE.pdeanim...    (only: time readEncoded of each file)
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "format/chunks.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"

using namespace pdeanim;

static size_t chunkBytes(ZSTD_CCtx* cctx, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> chunk;
  appendChunk(&chunk, kChunkSegm, payload, 19, cctx);
  return chunk.size();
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
    if (std::getenv("READTIME")) {  // readEncoded of the whole file, best of 5 runs of >= 0.3 s
      double best = 1e30;
      for (int run = 0; run < 5; ++run) {
        int reps = 0;
        const auto t0 = std::chrono::steady_clock::now();
        double dt = 0;
        do {
          Encoded tmp;
          readEncoded(bytes.data(), bytes.size(), &tmp);
          ++reps;
          dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        } while (dt < 0.3);
        best = std::min(best, dt / reps);
      }
      std::printf("READTIME %s ms %.3f vertices_frames_per_s %.4g\n", argv[a], best * 1e3,
                  double(e.header.vertex_count) * e.header.frame_count / best);
      continue;
    }
    std::vector<ChunkInfo> chunks;
    st = listChunks(bytes.data(), bytes.size(), &chunks);
    if (!st.ok()) return 1;
    size_t segm = 0, segg = 0, motn = 0;
    for (const ChunkInfo& c : chunks) {
      const size_t n = c.totalSize();
      if (c.type == kChunkSegm) segm += n;
      if (c.type == kChunkSegg) segg += n;
      if (c.type == kChunkMotn) motn += n;
    }
    const double vf = double(e.header.vertex_count) * e.header.frame_count;
    // Recompute the planes chunks (equal to the file's for a 2.0 file) and each variant.
    size_t planes = 0, raw_planes = 0;
    std::vector<size_t> best(kQVariantCount, 0), coded_only(kQVariantCount, 0), coded_zstd(kQVariantCount, 0);
    size_t segments = 0, head_raw = 0, head_zstd = 0, stream4 = 0, mfields = 0;
    for (const Segment& s : e.segments) {
      if (s.grid) continue;
      ++segments;
      std::vector<uint8_t> p;
      encodeSegment(s, QCoding::Planes, &p);
      const size_t pc = chunkBytes(cctx, p);
      planes += pc;
      raw_planes += p.size();
      {
        // The term fields before "Q_Bytes" (the same in both codings): the planes payload
        // ends with Q_Bytes = P and P * 8 * with_q plane bytes.
        std::vector<uint8_t> c;
        encodeSegment(s, QCoding::Coded, &c, kQVariantFormat);
        size_t with_q = 0;
        for (const Term& t : s.terms) {
          with_q += t.time != TimeKind::HermiteCont;
          mfields += t.time == TimeKind::Exp || t.time == TimeKind::Trig || t.time == TimeKind::HermiteEnd;
        }
        size_t hlen = 0;
        for (size_t pl = 0; pl <= 4; ++pl)
          if (p.size() >= 1 + pl * 8 * with_q && p[p.size() - 1 - pl * 8 * with_q] == pl) hlen = p.size() - 1 - pl * 8 * with_q;
        const std::vector<uint8_t> head(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(hlen));
        head_raw += head.size();
        head_zstd += chunkBytes(cctx, head);
        stream4 += c.size() - hlen - 1;
      }
      for (int v = 0; v < kQVariantCount; ++v) {
        std::vector<uint8_t> c;
        encodeSegment(s, QCoding::Coded, &c, v);
        const size_t cz = chunkBytes(cctx, c);
        coded_only[v] += c.size() + 20;  // header 16 + checksum 4
        coded_zstd[v] += cz;
        best[v] += cz < pc ? cz : pc;
      }
    }
    if (const char* dir = std::getenv("REWRITE")) {  // the file as this writer writes it
      std::vector<uint8_t> out;
      std::string name = argv[a];
      name = std::string(dir) + "/" + name.substr(name.find_last_of('/') + 1);
      if (!writeEncoded(e, WriteOptions(), &out).ok() || !writeFileAtomic(name, out.data(), out.size()).ok()) return 1;
      std::printf("REWRITE %s bytes %zu bpvf %.4f\n", name.c_str(), out.size(), 8.0 * out.size() / (double(e.header.vertex_count) * e.header.frame_count));
    }
    const size_t other = bytes.size() - segm;
    std::printf("FILE %s bytes %zu segm %zu segg %zu motn %zu segments %zu vf %.0f planes_recomputed %zu bpvf %.4f\n",
                argv[a], bytes.size(), segm, segg, motn, segments, vf, planes, 8.0 * bytes.size() / vf);
    std::printf("HEAD %s head_raw %zu head_chunk %zu stream %zu m_fields %zu\n", argv[a], head_raw, head_zstd, stream4, mfields);
    for (int v = 0; v < kQVariantCount; ++v)
      std::printf("VAR %d %s segm_best %zu segm_coded_raw %zu segm_coded_zstd %zu file %zu bpvf %.4f\n", v, argv[a],
                  best[v], coded_only[v], coded_zstd[v], other + best[v], 8.0 * (other + best[v]) / vf);
  }
  ZSTD_freeCCtx(cctx);
  return 0;
}
