// Segment loads of the runtime's default handle, timed one by one: for each file, a
// pdeanim::Decoder evaluates at the middle of every segment, from the last segment to the
// first (so that no load finds its predecessor loaded: each is a seek's load), `reps`
// times. Prints per file the median and the worst load in µs and the chunks decoded per
// load. Fixed work, so that `perf stat -e instructions:u` compares two builds where the
// machine is too busy for times.
//   build-research/bin/pdeanim_decoder_load_bench [--reps N] FILE...
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

#include "format/pdeanim_format.h"
#include "runtime/decoder.h"

int main(int argc, char** argv) {
  int reps = 3;
  std::vector<const char*> files;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else files.push_back(argv[i]);
  }
  std::printf("file\tloads\tmedian_us\tworst_us\tchunks_per_load\n");
  for (const char* path : files) {
    std::ifstream in(path, std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    pdeanim::Decoder d;
    if (!d.open(bytes.data(), bytes.size()).ok()) {
      std::fprintf(stderr, "%s: cannot open\n", path);
      return 1;
    }
    pdeanim::RandomAccessReader index;
    if (!index.open(bytes.data(), bytes.size()).ok()) return 1;
    std::vector<float> out(3 * static_cast<size_t>(d.header()->vertex_count));
    std::vector<double> us;
    for (int r = 0; r < reps; ++r)
      for (size_t k = index.segmentCount(); k-- > 0;) {
        const pdeanim::SeekEntry& e = index.seekTable()[k];
        const auto t0 = std::chrono::steady_clock::now();
        if (!d.evaluate(0.5 * (e.t0 + e.t1), out.data(), nullptr).ok()) return 1;
        us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      }
    std::sort(us.begin(), us.end());
    std::printf("%s\t%zu\t%.1f\t%.1f\t%.2f\n", path, us.size(), us[us.size() / 2], us.back(),
                static_cast<double>(d.segmentChunkDecodes()) / us.size());
  }
  return 0;
}
