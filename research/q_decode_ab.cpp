// The q values of every 'SEGR'/'SEGM' segment decoded by the reference RangeDecoder
// (format/q_coding.cpp decodeQStream) and by the fast path (PaddedRangeDecoder with
// DecodeBuffers) from the same stream (research/README.md, "Segment load speed"): per
// segment the best of 7 runs of each, and a check that both give the coded values.
//
//   pdeanim_q_decode_ab FILE.pdeanim...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"

int main(int argc, char** argv) {
  using namespace pdeanim;
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  DecodeBuffers buffers;
  std::printf("file\tsegment\tterms\tbytes\treference_ms\tfast_ms\tratio\n");
  for (int f = 1; f < argc; ++f) {
    std::vector<uint8_t> bytes;
    Encoded e;
    if (!readFile(argv[f], &bytes).ok() || !readEncoded(bytes.data(), bytes.size(), &e).ok()) {
      std::fprintf(stderr, "%s: not readable\n", argv[f]);
      return 1;
    }
    for (size_t i = 0; i < e.segments.size(); ++i) {
      const Segment& s = e.segments[i];
      if (s.grid) continue;
      const std::vector<int64_t> pred = hermitePredictors(s);
      const std::vector<int32_t> res = qResiduals(s, pred);
      const std::vector<QTermInfo> info = qTermInfo(s, pred);
      std::vector<uint8_t> stream;
      encodeQStream(res, info, &stream);
      std::vector<int32_t> out;
      double ref = 1e30, fast = 1e30;
      for (int r = 0; r < 7; ++r) {
        Clock::time_point t0 = Clock::now();
        const Status a = decodeQStream(stream.data(), stream.size(), info, &out);
        ref = std::min(ref, since(t0));
        if (!a.ok() || out != res) return 2;
        t0 = Clock::now();
        const Status b = decodeQStream(stream.data(), stream.size(), info, &buffers, &out);
        fast = std::min(fast, since(t0));
        if (!b.ok() || out != res) return 3;
      }
      std::printf("%s\t%zu\t%zu\t%zu\t%.3f\t%.3f\t%.3f\n", argv[f], i, info.size(), stream.size(), ref * 1e3,
                  fast * 1e3, ref / fast);
    }
  }
  return 0;
}
