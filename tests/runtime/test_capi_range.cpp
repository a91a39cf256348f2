// The C API's engine-scheduled evaluation (pdeanim_prepare + pdeanim_evaluate_range) and
// pdeanim_version: a pose split into 1, 3 and 7 vertex ranges is pdeanim_evaluate's, byte
// for byte, and nothing outside a range is written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

#include "codec/encode_file.h"
#include "format/pdeanim_format.h"
#include "runtime/pdeanim.h"
#include "tests/test_decode_window.h"
#include "tools/sim/procedural.h"

namespace pdeanim {
namespace {

std::vector<uint8_t> barFile(sim::Motion motion, int parts, uint32_t* vertices) {
  sim::BarOptions b;
  b.rings = 21;
  b.sides = 8;
  b.frames = 60;
  b.motion = motion;
  const Animation anim = sim::makeBar(b);
  EncodeOptions o;
  o.max_error = 1e-3;
  o.max_segment_frames = 12;  // several segments: prepare has to load
  o.parts = parts;
  EncodeResult r;
  EXPECT_TRUE(encodeFile(anim, o, "{}", &r).ok());
  *vertices = anim.vertex_count;
  return r.bytes;
}

// The pose at t through `ranges` equal ranges, each into a buffer filled with 0xA5 bytes:
// every byte outside its range must stay 0xA5; the union is returned.
std::vector<float> byRanges(pdeanim_decoder* d, double t, uint32_t vertices, uint32_t ranges) {
  std::vector<float> out(3 * static_cast<size_t>(vertices));
  EXPECT_EQ(pdeanim_prepare(d, t), PDEANIM_OK) << pdeanim_evaluate_error();
  for (uint32_t r = 0; r < ranges; ++r) {
    const uint32_t b = static_cast<uint32_t>(static_cast<uint64_t>(vertices) * r / ranges);
    const uint32_t e = static_cast<uint32_t>(static_cast<uint64_t>(vertices) * (r + 1) / ranges);
    std::vector<float> part(out.size());
    std::memset(part.data(), 0xA5, part.size() * sizeof(float));
    EXPECT_EQ(pdeanim_evaluate_range(d, t, b, e - b, part.data(), nullptr), PDEANIM_OK) << pdeanim_evaluate_error();
    const uint8_t* bytes = reinterpret_cast<const uint8_t*>(part.data());
    for (size_t k = 0; k < part.size() * sizeof(float); ++k) {
      const size_t v = k / (3 * sizeof(float));
      if (v < b || v >= e) {
        EXPECT_EQ(bytes[k], 0xA5) << "byte " << k << " outside [" << b << ", " << e << ") written";
        if (bytes[k] != 0xA5) break;
      }
    }
    std::memcpy(out.data() + 3 * static_cast<size_t>(b), part.data() + 3 * static_cast<size_t>(b),
                3 * static_cast<size_t>(e - b) * sizeof(float));
  }
  return out;
}

void expectRangesMatch(pdeanim_decoder* d, uint32_t vertices, const char* what) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(pdeanim_time_start(d) - 0.2, pdeanim_time_end(d) + 0.2);
  std::vector<float> whole(3 * static_cast<size_t>(vertices));
  for (int i = 0; i < 24; ++i) {
    const double t = i % 6 == 0 ? pdeanim_time_start(d) + i / 60.0 : u(rng);  // frame times and between
    for (uint32_t ranges : {1u, 3u, 7u}) {
      const std::vector<float> got = byRanges(d, t, vertices, ranges);
      ASSERT_EQ(pdeanim_evaluate(d, t, whole.data(), nullptr), PDEANIM_OK) << pdeanim_evaluate_error();
      ASSERT_EQ(std::memcmp(got.data(), whole.data(), whole.size() * sizeof(float)), 0)
          << what << ": t = " << t << ", " << ranges << " ranges";
    }
  }
}

TEST(CapiRange, OneThreeAndSevenRangesAreTheWholePoseByteForByte) {
  struct Case {
    sim::Motion motion;
    int parts;
    const char* what;
  };
  for (const Case& c : {Case{sim::Motion::Wave, -1, "wave, parts"}, Case{sim::Motion::Twist, 0, "twist, no parts"}}) {
    uint32_t vertices = 0;
    const std::vector<uint8_t> bytes = barFile(c.motion, c.parts, &vertices);
    for (uint32_t window : {0u, 4u}) {
      pdeanim_decoder* d = nullptr;
      ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
      ASSERT_EQ(pdeanim_set_window_frames(d, window), PDEANIM_OK);
      expectRangesMatch(d, vertices, c.what);
      ASSERT_EQ(pdeanim_set_time_policy(d, 1), PDEANIM_OK);  // loop: t beyond the end wraps
      expectRangesMatch(d, vertices, c.what);
      pdeanim_close(d);
    }
    pdeanim_decoder* s = nullptr;  // a stream: prepare loads nothing
    ASSERT_EQ(pdeanim_stream_create(&s), PDEANIM_OK);
    ASSERT_EQ(pdeanim_stream_feed(s, bytes.data(), bytes.size()), PDEANIM_OK);
    expectRangesMatch(s, vertices, c.what);
    pdeanim_close(s);
  }
}

using window_fixtures::WindowFile;
using window_fixtures::windowBytes;
using window_fixtures::windowEncoded;

// Grid segments (the quantized positions of spec §12.12) between curve segments, with
// motion frames: the test files of the windowed decoder.
TEST(CapiRange, GridSegmentsByRangesAreTheWholePose) {
  WindowFile w;
  w.grid = {true, false, true, true};
  const Encoded e = windowEncoded(w);
  const std::vector<uint8_t> bytes = windowBytes(e, 0);
  for (uint32_t window : {0u, 2u}) {
    pdeanim_decoder* d = nullptr;
    ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
    ASSERT_EQ(pdeanim_set_window_frames(d, window), PDEANIM_OK);
    expectRangesMatch(d, e.header.vertex_count, "grid segments");
    pdeanim_close(d);
  }
}

TEST(CapiRange, RangesOnSeveralThreadsAfterOnePrepare) {
  uint32_t vertices = 0;
  const std::vector<uint8_t> bytes = barFile(sim::Motion::Wave, -1, &vertices);
  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  std::vector<float> whole(3 * static_cast<size_t>(vertices)), got(whole.size());
  for (double t : {0.05, 0.51, 0.93}) {
    ASSERT_EQ(pdeanim_prepare(d, t), PDEANIM_OK);
    std::vector<std::thread> workers;
    std::vector<int> results(4, -1);
    for (uint32_t k = 0; k < 4; ++k)
      workers.emplace_back([&, k] {
        const uint32_t b = vertices * k / 4, e = vertices * (k + 1) / 4;
        results[k] = pdeanim_evaluate_range(d, t, b, e - b, got.data(), nullptr);
      });
    for (std::thread& w : workers) w.join();
    for (int r : results) EXPECT_EQ(r, PDEANIM_OK);
    ASSERT_EQ(pdeanim_evaluate(d, t, whole.data(), nullptr), PDEANIM_OK);
    EXPECT_EQ(std::memcmp(got.data(), whole.data(), whole.size() * sizeof(float)), 0) << t;
  }
  pdeanim_close(d);
}

TEST(CapiRange, RangeOnlyReadsAndChecksItsArguments) {
  uint32_t vertices = 0;
  const std::vector<uint8_t> bytes = barFile(sim::Motion::Wave, -1, &vertices);
  pdeanim_decoder* d = nullptr;
  ASSERT_EQ(pdeanim_open_memory(bytes.data(), bytes.size(), &d), PDEANIM_OK);
  std::vector<float> p(3 * static_cast<size_t>(vertices)), n(p.size());
  const double late = pdeanim_time_end(d);
  // Nothing loaded yet: a range never decodes.
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, 0, vertices, p.data(), nullptr), PDEANIM_NOT_AVAILABLE);
  EXPECT_STRNE(pdeanim_evaluate_error(), "");
  ASSERT_EQ(pdeanim_prepare(d, 0.0), PDEANIM_OK);
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, 0, vertices, p.data(), nullptr), PDEANIM_OK);
  // Another segment's t: not loaded by that prepare.
  EXPECT_EQ(pdeanim_evaluate_range(d, late, 0, vertices, p.data(), nullptr), PDEANIM_NOT_AVAILABLE);
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, 0, vertices, p.data(), n.data()), PDEANIM_INVALID_ARGUMENT);
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, vertices, 1, p.data(), nullptr), PDEANIM_INVALID_ARGUMENT);
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, 1, UINT32_MAX, p.data(), nullptr), PDEANIM_INVALID_ARGUMENT);
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, vertices, 0, p.data(), nullptr), PDEANIM_OK);  // empty range at the end
  EXPECT_EQ(pdeanim_evaluate_range(d, 0.0, 0, vertices, nullptr, nullptr), PDEANIM_INVALID_ARGUMENT);
  EXPECT_EQ(pdeanim_evaluate_range(nullptr, 0.0, 0, vertices, p.data(), nullptr), PDEANIM_INVALID_ARGUMENT);
  EXPECT_EQ(pdeanim_evaluate_range(d, std::nan(""), 0, vertices, p.data(), nullptr), PDEANIM_BAD_INPUT);
  EXPECT_EQ(pdeanim_prepare(d, INFINITY), PDEANIM_BAD_INPUT);
  EXPECT_EQ(pdeanim_prepare(nullptr, 0.0), PDEANIM_INVALID_ARGUMENT);
  pdeanim_close(d);
  pdeanim_decoder* s = nullptr;  // a stream before its static part
  ASSERT_EQ(pdeanim_stream_create(&s), PDEANIM_OK);
  EXPECT_EQ(pdeanim_prepare(s, 0.0), PDEANIM_NOT_AVAILABLE);
  EXPECT_EQ(pdeanim_evaluate_range(s, 0.0, 0, 0, p.data(), nullptr), PDEANIM_NOT_AVAILABLE);
  pdeanim_close(s);
}

TEST(CapiVersion, TheLibraryIsThisHeadersVersion) {
  EXPECT_EQ(pdeanim_version(), static_cast<uint32_t>(PDEANIM_VERSION));
  EXPECT_EQ(pdeanim_version(), static_cast<uint32_t>(PDEANIM_VERSION_MAJOR * 10000 + PDEANIM_VERSION_MINOR * 100 +
                                                     PDEANIM_VERSION_PATCH));
  int major = -1, minor = -1, patch = -1;
  ASSERT_EQ(std::sscanf(pdeanim_version_string(), "%d.%d.%d", &major, &minor, &patch), 3) << pdeanim_version_string();
  EXPECT_EQ(major, PDEANIM_VERSION_MAJOR);
  EXPECT_EQ(minor, PDEANIM_VERSION_MINOR);
  EXPECT_EQ(patch, PDEANIM_VERSION_PATCH);
  char expect[32];
  std::snprintf(expect, sizeof expect, "%d.%d.%d", PDEANIM_VERSION_MAJOR, PDEANIM_VERSION_MINOR, PDEANIM_VERSION_PATCH);
  EXPECT_STREQ(pdeanim_version_string(), expect);
}

}  // namespace
}  // namespace pdeanim
