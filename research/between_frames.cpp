// Between-frames study: how a file evaluates at times between its source frames.
//
// For each scene (a folder with mesh.obj + anim.pc2): keep every 2nd source frame (fps / 2),
// encode that to the bound with encodeFile, then evaluate at the dropped frames' times and
// compare with the true dropped frames. Methods:
//   closed     the Evaluator's closed form at t (format 2.2's evaluation between frames)
//   samples    cubic (uniform Catmull-Rom) interpolation of the file's positions at the four
//              kept frames around t, one-sided at the ends of a segment (FrameSampler)
//   linear     linear interpolation of the true kept frames (the straight line to beat)
//   cr_true    Catmull-Rom of the true kept frames (what 'samples' approaches as the bound -> 0)
//   lin_file   linear interpolation of the file's positions at the two kept frames around t
//              (what a player that interpolates decoded frames shows)
// Errors are vertex distances relative to the reference length (first frame's bbox diagonal).
// Output: one TSV row per scene and method: max and mean error over all dropped frames.
//
//   build-research/bin/pdeanim_between_frames [--max-error E] DIR...
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "codec/cuts.h"
#include "codec/encode_file.h"
#include "runtime/frame_sampler.h"
#include "format/pdeanim_format.h"
#include "tools/io/animation_io.h"

using namespace pdeanim;

namespace {

struct Err {
  double max = 0, sum = 0;
  size_t n = 0;
  void add(const float* a, const float* b, uint32_t vertices, double ref) {
    for (uint32_t v = 0; v < vertices; ++v) {
      const double dx = double(a[3 * v]) - b[3 * v], dy = double(a[3 * v + 1]) - b[3 * v + 1],
                   dz = double(a[3 * v + 2]) - b[3 * v + 2];
      const double e = std::sqrt(dx * dx + dy * dy + dz * dz) / ref;
      max = std::max(max, e);
      sum += e;
      ++n;
    }
  }
  double mean() const { return n ? sum / n : 0.0; }
};

void catmullRom(const float* p0, const float* p1, const float* p2, const float* p3, double w, size_t n, float* out) {
  const double w2 = w * w, w3 = w2 * w;
  const double a = 0.5 * (-w + 2 * w2 - w3), b = 0.5 * (2 - 5 * w2 + 3 * w3), c = 0.5 * (w + 4 * w2 - 3 * w3),
               d = 0.5 * (-w2 + w3);
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<float>(a * p0[i] + b * p1[i] + c * p2[i] + d * p3[i]);
}

}  // namespace

int main(int argc, char** argv) {
  double max_error = 1e-3;
  std::vector<std::string> dirs;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--max-error") && i + 1 < argc)
      max_error = std::atof(argv[++i]);
    else
      dirs.push_back(argv[i]);
  }
  std::printf("scene\tvertices\tkept_frames\tmethod\tmax\tmean\n");
  for (const std::string& dir : dirs) {
    Animation full;
    Status s = io::loadAnimation(dir + "/mesh.obj", dir + "/anim.pc2", 60.0, &full);
    if (!s.ok()) {
      std::fprintf(stderr, "%s: %s\n", dir.c_str(), s.toString().c_str());
      return 1;
    }
    Animation half = full;
    half.frame_count = (full.frame_count + 1) / 2;
    half.fps = full.fps / 2;
    half.positions.resize(size_t(half.frame_count) * full.vertex_count * 3);
    for (uint32_t f = 0; f < half.frame_count; ++f)
      std::memcpy(half.frame(f), full.frame(2 * f), sizeof(float) * 3 * full.vertex_count);
    EncodeOptions options;
    options.max_error = max_error;
    options.threads = 1;
    EncodeResult result;
    s = encodeFile(half, options, "{}", &result);
    if (!s.ok()) {
      std::fprintf(stderr, "%s: encode: %s\n", dir.c_str(), s.toString().c_str());
      return 1;
    }
    Encoded encoded;
    s = readEncoded(result.bytes.data(), result.bytes.size(), &encoded);
    Evaluator ev;
    if (s.ok()) s = ev.init(encoded);
    FrameSampler sampler;
    if (s.ok()) s = sampler.init(&ev, encoded.header, encoded.cuts);
    if (!s.ok()) {
      std::fprintf(stderr, "%s: read back: %s\n", dir.c_str(), s.toString().c_str());
      return 1;
    }
    const double ref = result.stats.reference_length;
    const uint32_t nv = full.vertex_count;
    const size_t n = size_t(nv) * 3;
    Err closed, samples, linear, cr_true, lin_file, samples_cuts;
    std::vector<char> cut(half.frame_count + 1, 0);
    for (const CutInfo& c : detectCuts(half, result.stats.reference_length)) cut[c.frame] = 1;
    std::vector<float> fm(n), fp(n);
    std::vector<float> fa(n), fb(n);
    std::vector<float> out(n), out2(n);
    for (uint32_t f = 1; f + 1 < full.frame_count; f += 2) {
      const uint32_t k = f / 2;  // dropped frame f lies between kept frames k and k + 1
      const double t = (k + 0.5) / half.fps;
      const float* truth = full.frame(f);
      s = ev.evaluate(t, out.data());
      if (!s.ok()) return 2;
      closed.add(out.data(), truth, nv, ref);
      s = sampler.evaluate(t, out2.data());
      if (!s.ok()) {
        std::fprintf(stderr, "sampler: %s\n", s.toString().c_str());
        return 2;
      }
      samples.add(out2.data(), truth, nv, ref);
      for (size_t i = 0; i < n; ++i) out[i] = 0.5f * (half.frame(k)[i] + half.frame(k + 1)[i]);
      linear.add(out.data(), truth, nv, ref);
      const uint32_t km1 = k > 0 ? k - 1 : 0, kp2 = std::min(k + 2, half.frame_count - 1);
      catmullRom(half.frame(km1), half.frame(k), half.frame(k + 1), half.frame(kp2), 0.5, n, out.data());
      cr_true.add(out.data(), truth, nv, ref);
      if (!ev.evaluate(k / half.fps, fa.data()).ok() || !ev.evaluate((k + 1) / half.fps, fb.data()).ok()) return 2;
      for (size_t i = 0; i < n; ++i) out[i] = 0.5f * (fa[i] + fb[i]);
      lin_file.add(out.data(), truth, nv, ref);
      // Cubic whose taps never cross a cut (the missing one reflected), linear across one.
      if (cut[k]) {
        samples_cuts.add(out.data(), truth, nv, ref);
      } else {
        const bool left = k == 0 || cut[k - 1], right = k + 2 >= half.frame_count || cut[k + 1];
        if (!left && !ev.evaluate((k - 1) / half.fps, fm.data()).ok()) return 2;
        if (!right && !ev.evaluate((k + 2) / half.fps, fp.data()).ok()) return 2;
        for (size_t i = 0; i < n; ++i) {
          if (left) fm[i] = 2 * fa[i] - fb[i];
          if (right) fp[i] = 2 * fb[i] - fa[i];
        }
        catmullRom(fm.data(), fa.data(), fb.data(), fp.data(), 0.5, n, out.data());
        samples_cuts.add(out.data(), truth, nv, ref);
      }
    }
    // The encoder's proxy for the choice between cubic and linear (it has only the kept
    // frames): predict every other kept frame from its neighbours two kept frames apart.
    Err proxy_cubic, proxy_linear;
    for (uint32_t k = 3; k + 3 < half.frame_count; k += 2) {
      catmullRom(half.frame(k - 3), half.frame(k - 1), half.frame(k + 1), half.frame(k + 3), 0.5, n, out.data());
      proxy_cubic.add(out.data(), half.frame(k), nv, ref);
      for (size_t i = 0; i < n; ++i) out[i] = 0.5f * (half.frame(k - 1)[i] + half.frame(k + 1)[i]);
      proxy_linear.add(out.data(), half.frame(k), nv, ref);
    }
    const bool cubic = proxy_cubic.mean() <= proxy_linear.mean();
    std::fprintf(stderr, "%s: proxy mean cubic %.4g linear %.4g max cubic %.4g linear %.4g -> %s\n", dir.c_str(),
                 proxy_cubic.mean(), proxy_linear.mean(), proxy_cubic.max, proxy_linear.max, cubic ? "cubic" : "linear");
    const Err chosen = cubic ? samples : lin_file;
    std::fprintf(stderr, "%s: %zu cuts\n", dir.c_str(), size_t(std::count(cut.begin(), cut.end(), 1)));
    std::string name = dir;
    while (!name.empty() && name.back() == '/') name.pop_back();
    name = name.substr(name.find_last_of('/') + 1);
    const struct {
      const char* m;
      const Err* e;
    } rows[] = {{"closed", &closed}, {"samples", &samples}, {"linear", &linear}, {"cr_true", &cr_true}, {"lin_file", &lin_file}, {"chosen", &chosen}, {"samples_cuts", &samples_cuts}};
    for (const auto& r : rows)
      std::printf("%s\t%u\t%u\t%s\t%.4g\t%.4g\n", name.c_str(), nv, half.frame_count, r.m, r.e->max, r.e->mean());
    std::fflush(stdout);
  }
  return 0;
}
