// pdeanim CLI (internal) — the inputs `simulate` and `demo` make: an XPBD scene
// (tools/sim/scenes.h) or a procedural bar (tools/sim/procedural.h), with the
// shared scenes' meta.json fields, and the options that choose them.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "codec/animation.h"
#include "format/status.h"
#include "tools/io/output_files.h"

namespace pdeanim::cli {

// Wall-clock seconds since `a` (the simulation and demo timings).
using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point a);

struct SimArgs {
  std::string scene, motion, out_dir;
  uint32_t frames = 0, resolution = 0, rings = 61, sides = 16;
  double fps = 60.0, noise = 0.0, max_error = 1e-3;
  uint32_t threads = 2;
  std::vector<uint32_t> replace_frames;
  std::string json_path;
};

// ---------------------------------------------------------------------------------
// Inputs

struct Input {
  Animation anim;
  std::string name;            // scene name or "procedural-<motion>"
  double sim_seconds = 0.0;
  nlohmann::json meta;         // meta.json (same fields as the shared scenes' where they apply)
};

double frameDiagonal(const Animation& a, uint32_t f);
// The fields of the shared scenes' meta.json computed from the frames.
void addMotionFields(const Animation& a, nlohmann::json* meta);
// mesh.obj + anim.pc2 + meta.json of `in` staged in `dir`.
Status stageSource(const Input& in, const std::string& dir, io::OutputFiles* outputs);
// One error line for command `cmd`; returns exit code 1.
int fail(const char* cmd, const Status& s);
// Resolves --scene / --motion (exclusive; neither = the default scene) into *in; stride:
// simulate every stride-th frame only. Returns an exit code (0, or 2 for bad usage).
int makeInput(const char* cmd, const SimArgs& a, uint32_t stride, Input* in);
// --scene, --motion, --frames, --resolution, --fps, --rings, --sides, --noise.
void addInputOptions(CLI::App* sub, SimArgs* a);

}  // namespace pdeanim::cli
