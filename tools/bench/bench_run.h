// pdeanim bench — the rate–distortion benchmark of one animation: every method is
// encoded, decoded from its own bytes and measured against the source on every frame.
// Used by `pdeanim bench` (tools/cmd_bench.cpp) and meant for `pdeanim demo`.
//
// Methods (the ids are the CSV column `method`):
//   pdeanim       at each bound (encodeFile)
//   pdeanim-paper paper mode (no bound; its reached error is reported)
//   draco         one Draco mesh per frame, coarsest quantization meeting the bound
//   gltf-f32      .glb, float32 morph target per frame (lossless)
//   gltf-quant    .glb + KHR_mesh_quantization, coarsest int16 step meeting the bound
//   gltf-meshopt  gltf-quant + EXT_meshopt_compression
//   pca           Alexa & Müller 2000, smallest k meeting the bound
//   raw-zstd      float32 frames + zstd -19 (lossless)
// All errors are relative to the frame-0 bounding-box diagonal, except kg_error (the
// Karni–Gotsman measure, in percent).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"
#include "tools/bench/draco_frames.h"

namespace pdeanim::bench {

enum class Method : uint8_t { Pdeanim, PdeanimPaper, Draco, GltfF32, GltfQuant, GltfMeshopt, Pca, RawZstd };
constexpr int kMethodCount = 8;
const char* methodId(Method method);
bool parseMethod(const std::string& id, Method* method);
std::vector<Method> allMethods();
// Methods that do not target a bound (one row per scene, compared against every bound).
bool boundFree(Method method);

struct BenchRow {
  std::string scene, method, setting;  // setting: "1e-03", "paper", "float32", "k=12", ...
  double bound = 0.0;                  // relative bound the row was made for; 0 = bound-free
  uint32_t vertices = 0, frames = 0;
  size_t bytes = 0;
  double bpvf = 0.0;                   // 8 bytes / (V F)
  double max_error = 0.0, mean_error = 0.0, rms_error = 0.0, kg_error = 0.0;
  double encode_s = 0.0, decode_s = 0.0;  // decode: bytes -> all frames (best of a few runs)
  bool meets = true;                   // max_error <= bound (bound rows); false = "fails"
};

// Decode speed of pdeanim, Draco and meshopt in one run (vertices per second, bytes ->
// all frames), at one bound.
struct DecodeSpeed {
  std::string scene;
  double bound = 0.0;
  double pdeanim = 0.0, draco = 0.0, meshopt = 0.0;
};

struct BenchOptions {
  std::vector<double> bounds = {1e-2, 1e-3, 1e-4};
  std::vector<Method> methods = allMethods();
  uint32_t threads = 1;        // pdeanim encoder threads
  int draco_speed = kDracoSpeed;  // draco_encoder's default (compression level 7)
  std::string keep_dir;        // if set: every file written there as <scene>.<method>.<setting>.<ext>
  bool verbose = false;        // a line per method on stderr
};

struct SceneResult {
  std::vector<BenchRow> rows;
  std::vector<DecodeSpeed> speeds;  // one per bound (methods missing: 0)
};

Status benchScene(const std::string& scene, const Animation& anim, const BenchOptions& options, SceneResult* result);

// Does `row` count at `bound`: made for it (or bound-free) and within it?
bool rowMeets(const BenchRow& row, double bound);

// Reports over all scenes' rows.
std::string csvReport(const std::vector<BenchRow>& rows);
// Reads csvReport's text back (to redraw the reports without re-running: bench --from-csv).
Status parseCsvReport(const std::string& text, std::vector<BenchRow>* rows);
// The decode speeds (V F / decode_s of pdeanim, draco and gltf-meshopt) at each bound of
// each scene, as benchScene reports them.
std::vector<DecodeSpeed> speedsFromRows(const std::vector<BenchRow>& rows, const std::vector<double>& bounds);
std::string jsonReport(const std::vector<BenchRow>& rows, const std::vector<DecodeSpeed>& speeds);
// One table of bpvf per bound (scenes x methods, "fails" where a method cannot meet
// the bound) with geometric means over the scenes a method meets; then decode speed.
std::string markdownTable(const std::vector<BenchRow>& rows, double bound);
std::string markdownReport(const std::vector<BenchRow>& rows, const std::vector<double>& bounds,
                           const std::vector<DecodeSpeed>& speeds);

// The rate–distortion picture: log–log bpvf against max error, one panel per scene plus
// the geometric mean, one line per method (hand-written SVG).
std::string svgPlot(const std::vector<BenchRow>& rows, const std::vector<double>& bounds);

}  // namespace pdeanim::bench
