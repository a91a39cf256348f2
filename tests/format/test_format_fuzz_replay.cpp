// Replays every file of the fuzz seed corpus (tests/fuzz/corpus/) through the fuzz
// target's body without libFuzzer, so every build (and the ASan/UBSan CI job) runs it
// (zstd's regression_driver.c). Findings of fuzz runs are added to the corpus.
#include <gtest/gtest.h>

#include <dirent.h>

#include <algorithm>
#include <string>

#include "format/pdeanim_format.h"
#include "tests/fuzz/fuzz_entry.h"
#include "tests/test_patch_fixtures.h"

namespace pdeanim {
namespace {

std::vector<std::string> corpusFiles() {
  std::vector<std::string> out;
  if (DIR* d = ::opendir(PDEANIM_FUZZ_CORPUS_DIR)) {
    while (dirent* e = ::readdir(d)) {
      const std::string n = e->d_name;
      if (n[0] != '.') out.push_back(n);
    }
    ::closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(FormatFuzzReplay, EveryCorpusFilePassesTheFuzzProperties) {
  const std::vector<std::string> files = corpusFiles();
  ASSERT_GE(files.size(), 10u) << "seed corpus missing in " << PDEANIM_FUZZ_CORPUS_DIR;
  size_t valid = 0;
  for (const std::string& name : files) {
    std::vector<uint8_t> bytes;
    ASSERT_TRUE(readFile(std::string(PDEANIM_FUZZ_CORPUS_DIR) + "/" + name, &bytes).ok()) << name;
    const char* failure = fuzz::fuzzReaderOne(bytes.data(), bytes.size());
    EXPECT_EQ(failure, nullptr) << name << ": " << (failure ? failure : "");
    const std::vector<uint8_t> repaired = fuzz::withRepairedChecksums(bytes.data(), bytes.size());
    failure = fuzz::fuzzReaderOne(repaired.data(), repaired.size());
    EXPECT_EQ(failure, nullptr) << name << " (checksums repaired): " << (failure ? failure : "");
    Encoded e;
    valid += readEncoded(bytes.data(), bytes.size(), &e, fuzz::fuzzLimits()).ok();
  }
  EXPECT_GE(valid, 4u);  // the corpus holds valid files, not only broken ones
}

TEST(FormatFuzzReplay, EmptyAndTinyInputs) {
  EXPECT_EQ(fuzz::fuzzReaderOne(nullptr, 0), nullptr);
  const uint8_t one = 0x89;
  EXPECT_EQ(fuzz::fuzzReaderOne(&one, 1), nullptr);
}

// Writes the seed corpus. Run once with --gtest_also_run_disabled_tests after a format
// change; fuzz findings are added by scripts/fuzz.sh, not here.
TEST(FormatFuzzReplay, DISABLED_RegenerateSeedCorpus) {
  using namespace fixtures;
  const std::string dir = PDEANIM_FUZZ_CORPUS_DIR;
  auto put = [&](const std::string& name, const std::vector<uint8_t>& bytes) {
    ASSERT_TRUE(writeFileForTest(dir + "/" + name, bytes)) << name;
  };
  const std::vector<uint8_t> tiny19 = writeBytes(tinyEncoded(), 19), tiny0 = writeBytes(tinyEncoded(), 0);
  put("valid-minimal-raw", writeBytes(minimalEncoded(), 0));
  put("valid-minimal-zstd", writeBytes(minimalEncoded(), 19));
  put("valid-tiny-raw", tiny0);
  put("valid-tiny-zstd", tiny19);
  Encoded no_meta = tinyEncoded();
  no_meta.metadata_json.clear();
  put("valid-tiny-nometa", writeBytes(no_meta, 19));
  std::vector<RawChunk> chunks = splitFile(tiny19);
  chunks.insert(chunks.begin() + 5, RawChunk{chunkTypeFromChars('x', 't', 'R', 'A'), {1, 2, 3}});
  put("valid-tiny-skippable", joinFile(chunks));
  // A compressed skippable chunk that is skipped, not inflated (spec §4): its stored bytes
  // are not a zstd frame and it claims kMaxInflateRatio times their size.
  put("valid-tiny-skippable-zstd",
      insertChunk(tiny19, 5, chunkTypeFromChars('x', 't', 'R', 'a'), kChunkFlagZstd, 64 * kMaxInflateRatio,
                  std::vector<uint8_t>(64, 0xA5)));
  {
    // Chunks beyond the inflate ratio (spec §6): 64 KiB of zeros in one zstd frame, as a
    // skippable chunk and as 'meta'.
    const std::vector<uint8_t> zeros(1u << 16, 0);
    std::vector<uint8_t> frame(ZSTD_compressBound(zeros.size()));
    frame.resize(ZSTD_compress(frame.data(), frame.size(), zeros.data(), zeros.size(), 3));
    put("broken-inflate-skippable",
        insertChunk(tiny19, 5, chunkTypeFromChars('x', 't', 'R', 'a'), kChunkFlagZstd, 1u << 16, frame));
    Encoded no_meta = tinyEncoded();
    no_meta.metadata_json.clear();
    put("broken-inflate-meta", insertChunk(writeBytes(no_meta, 19), 5, kChunkMeta, kChunkFlagZstd, 1u << 16, frame));
  }
  put("valid-motion-raw", writeBytes(motionEncoded(), 0));
  put("valid-motion-zstd", writeBytes(motionEncoded(), 19));
  put("valid-grid-raw", writeBytes(gridEncoded(), 0));
  // 2.3: frame interpolation and 'CUTS', raw (the golden v2.3 file's bytes).
  put("valid-interpolation-raw", writeBytes(interpolationEncoded(), 0));
  // 2.1: every 'SEGM' range coded ("Q_Stream"), raw so mutations reach the range decoder.
  put("valid-tiny-coded-raw", writeBytes(tinyEncoded(), 0, QCodingChoice::Coded));
  put("valid-motion-coded-raw", writeBytes(motionEncoded(), 0, QCodingChoice::Coded));
  // 2.2: 'CRVS' chain steps as neighbour ranks, raw so mutations reach the rank decoder.
  put("valid-tiny-chains-raw", writeBytes(tinyEncoded(), 0, QCodingChoice::Auto, ChainCoding::Neighbours));
  {
    WriteOptions o;
    o.zstd_level = 0;
    o.part_order = PartOrder::Chains;  // 'PART' in chain order (2.2)
    std::vector<uint8_t> parts;
    ASSERT_TRUE(writeEncoded(motionEncoded(), o, &parts).ok());
    put("valid-motion-parts-raw", parts);
  }
  // 2.2: a range-coded 'MOTN' and every segment as 'SEGR' (tests/format/test_format_streams.cpp
  // writes the same file).
  {
    WriteOptions o;
    o.zstd_level = 0;
    o.motn_coding = MotionCodingChoice::Stream;
    o.segr_coding = SegrCoding::Always;
    o.rans_coding = RansCoding::Never;
    std::vector<uint8_t> f;
    ASSERT_TRUE(writeEncoded(streamsEncoded(), o, &f).ok());
    put("valid-streams-raw", f);
    // 2.4: the same with every segment as 'SEGQ' (the 2.4 golden file's bytes).
    o.rans_coding = RansCoding::Auto;
    ASSERT_TRUE(writeEncoded(streamsEncoded(), o, &f).ok());
    put("valid-segq-raw", f);
  }
  // 2.2: knots with a jump (HermiteJump), raw, with byte planes and range coded.
  put("valid-cuts-raw", writeBytes(cutsEncoded(), 0, QCodingChoice::Planes));
  put("valid-cuts-coded-raw", writeBytes(cutsEncoded(), 0, QCodingChoice::Coded));
  // 2.2: 'TOPO' "Topology_Method" 1 (meshoptimizer's index codec), raw.
  put("valid-topo-meshopt-raw", writeBytes(topoEncoded(), 0));
  // 2.2: value-only chains (time kinds 8-10) in byte planes and range coded.
  put("valid-value-raw", writeBytes(valueEncoded(), 0, QCodingChoice::Planes));
  put("valid-value-coded-raw", writeBytes(valueEncoded(), 0, QCodingChoice::Coded));
  // Broken ones.
  put("broken-truncated", std::vector<uint8_t>(tiny19.begin(), tiny19.begin() + tiny19.size() / 2));
  std::vector<uint8_t> b = tiny19;
  b[b.size() / 2] ^= 1;
  put("broken-checksum", b);
  b = tiny0;
  b.push_back(0);
  put("broken-trailing", b);
  chunks = splitFile(tiny19);
  chunks.insert(chunks.begin() + 5, RawChunk{kChunkCorr, {0}});
  put("broken-corr", joinFile(chunks));
  chunks = splitFile(tiny19);
  chunks.insert(chunks.begin() + 2, RawChunk{chunkTypeFromChars('X', 'T', 'R', 'A'), {}});
  put("broken-critical", joinFile(chunks));
  b = tiny0;
  b[10] = kFormatVersionMinor + 1;
  put("broken-version", b);
  chunks = splitFile(tiny0);
  std::swap(chunks[6], chunks[7]);
  put("broken-order", joinFile(chunks));
}

}  // namespace
}  // namespace pdeanim
