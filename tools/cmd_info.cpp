// pdeanim info FILE [--json] — what a .pdeanim file holds and where its bytes go.
//
// The file is fully read and validated first (readEncoded), so any damaged or truncated
// file is reported as "pdeanim info: <Status>" with exit code 1 and nothing else.
#include <cinttypes>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "format/pdeanim_format.h"
#include "tools/commands.h"

namespace pdeanim::cli {
namespace {

struct InfoArgs {
  std::string path;
  bool json = false;
};

const char* paramName(uint8_t p) {
  switch (p) {
    case 0: return "chord";
    case 1: return "per-axis";
    case 2: return "mixed";
  }
  return "?";
}

struct Summary {
  Encoded encoded;
  std::vector<ChunkInfo> chunks;
  FileBytes bytes;
  size_t file_size = 0;
  unsigned version_major = 0, version_minor = 0;  // of the file (a 2.0 reader also reads 1.0)
  size_t terms = 0, curves_with_offsets = 0, bases = 0;
};

Status summarize(const std::string& path, Summary* s) {
  std::vector<uint8_t> data;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &data));
  s->file_size = data.size();
  PDEANIM_RETURN_IF_ERROR(readEncoded(data.data(), data.size(), &s->encoded));
  s->version_major = data[8] | (data[9] << 8);  // "Version_Major", "Version_Minor" (checked by readEncoded)
  s->version_minor = data[10] | (data[11] << 8);
  PDEANIM_RETURN_IF_ERROR(listChunks(data.data(), data.size(), &s->chunks));
  PDEANIM_RETURN_IF_ERROR(measureFile(data.data(), data.size(), &s->bytes));
  for (const Segment& seg : s->encoded.segments) s->terms += seg.terms.size();
  for (const Curve& c : s->encoded.curves) {
    s->curves_with_offsets += !c.offsets.empty();
    for (const auto& axis : c.bases) s->bases += axis.size();
  }
  return Status();
}

// Bits per vertex per frame of the whole file (spec/rationale.md, "Error measures").
double bitsPerVertexFrame(const Summary& s) {
  const Header& h = s.encoded.header;
  const double vf = static_cast<double>(h.vertex_count) * h.frame_count;
  return vf > 0 ? 8.0 * static_cast<double>(s.file_size) / vf : 0.0;
}

std::string hexFlags(uint32_t flags) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%x", flags);
  return buf;
}

void printText(const Summary& s, const std::string& path) {
  const Header& h = s.encoded.header;
  std::printf("%s: %zu bytes, .pdeanim v%u.%u\n", path.c_str(), s.file_size, s.version_major, s.version_minor);
  std::printf("header\n");
  std::printf("  vertices %u, triangles %u, curves %u (%zu with offsets, %zu space bases), segments %u, terms %zu\n",
              h.vertex_count, h.triangle_count, h.curve_count, s.curves_with_offsets, s.bases, h.segment_count, s.terms);
  std::printf("  frames %u at %g fps, time [%.9g, %.9g] s\n", h.frame_count, h.fps, h.t_start, h.t_end);
  std::printf("  bbox (%g, %g, %g) .. (%g, %g, %g)\n", h.bbox_min[0], h.bbox_min[1], h.bbox_min[2], h.bbox_max[0],
              h.bbox_max[1], h.bbox_max[2]);
  std::printf("  max_error %g, error_bound %g%s, u_bits %u, param %s, flags %s\n", h.max_error, h.error_bound,
              h.error_bound == 0.0f ? " (none)" : "", h.u_bits, paramName(h.param), hexFlags(h.flags).c_str());
  if (!s.encoded.motion.empty())
    std::printf("  motion frames: %u parts, %u knots\n", s.encoded.motion.part_count, s.encoded.motion.knot_count);
  if (h.flags & kHeaderFlagFrameInterpolation) {
    std::string cuts;
    for (size_t i = 0; i < s.encoded.cuts.size() && i < 16; ++i) cuts += (i ? ", " : "") + std::to_string(s.encoded.cuts[i]);
    if (s.encoded.cuts.size() > 16) cuts += ", ...";
    std::printf("  between frames: Catmull-Rom of the frames (spec 12.13), %zu clip cuts%s%s%s\n", s.encoded.cuts.size(),
                cuts.empty() ? "" : " (after frames ", cuts.c_str(), cuts.empty() ? "" : ")");
  } else {
    std::printf("  between frames: the closed form at t\n");
  }
  std::printf("  %.3f bits per vertex per frame\n", bitsPerVertexFrame(s));

  std::printf("chunks\n  %3s  %-6s %10s %10s %10s  %s\n", "#", "type", "offset", "stored", "raw", "flags");
  for (size_t i = 0; i < s.chunks.size(); ++i) {
    const ChunkInfo& c = s.chunks[i];
    std::printf("  %3zu  %-6s %10" PRIu64 " %10u %10u  %s\n", i, chunkTypeName(c.type).c_str(), c.offset, c.stored_size,
                c.raw_size, (c.flags & kChunkFlagZstd) ? "zstd" : "-");
  }

  const FileBytes& b = s.bytes;
  const double total = static_cast<double>(b.total());
  auto row = [&](const char* name, uint64_t n, const char* what) {
    std::printf("  %-13s %10" PRIu64 "  %5.1f%%  %s\n", name, n, total > 0 ? 100.0 * n / total : 0.0, what);
  };
  std::printf("bytes by kind (chunk framing included)\n");
  row("header", b.header, "file header + 'HEAD' + footer");
  row("topology", b.topology, "'TOPO' triangles");
  row("curves", b.curves, "'CRVS' curve chains + space bases");
  row("parameters", b.parameters, "'PARM' quantized u");
  row("detail", b.detail, "'DETL' static offsets");
  row("motion", b.motion, "'PART' + 'MOTN' motion frames");
  if (b.cuts > 0) row("cuts", b.cuts, "'CUTS' clip cuts");
  row("coefficients", b.coefficients, "'SEGM' terms");
  row("metadata", b.metadata, "'meta' JSON");
  row("seek", b.seek, "'SEEK' seek table");
  if (b.other > 0) row("other", b.other, "unknown skippable chunks");
  row("total", b.total(), "");

  std::printf("segments\n  %5s %14s %14s %14s %8s %10s\n", "#", "t0", "t1", "frames", "terms", "bytes");
  size_t k = 0;
  for (size_t i = 0; i < s.encoded.segments.size(); ++i) {
    const Segment& seg = s.encoded.segments[i];
    while (k < s.chunks.size() && !chunkIsSegment(s.chunks[k].type)) ++k;
    const uint64_t bytes = k < s.chunks.size() ? s.chunks[k++].totalSize() : 0;
    char frames[32];
    std::snprintf(frames, sizeof frames, "%u..%u", seg.frame_begin, seg.frame_end);
    std::printf("  %5zu %14.9g %14.9g %14s %8zu %10" PRIu64 "\n", i, seg.t0, seg.t1, frames, seg.terms.size(), bytes);
  }
  if (!s.encoded.metadata_json.empty()) std::printf("metadata\n  %s\n", s.encoded.metadata_json.c_str());
}

void printJson(const Summary& s, const std::string& path) {
  using nlohmann::json;
  const Header& h = s.encoded.header;
  json j;
  j["file"] = path;
  j["size"] = s.file_size;
  j["version"] = std::to_string(s.version_major) + "." + std::to_string(s.version_minor);
  j["parts"] = s.encoded.motion.part_count;
  j["header"] = {{"flags", h.flags},
                 {"vertex_count", h.vertex_count},
                 {"triangle_count", h.triangle_count},
                 {"curve_count", h.curve_count},
                 {"segment_count", h.segment_count},
                 {"frame_count", h.frame_count},
                 {"fps", h.fps},
                 {"t_start", h.t_start},
                 {"t_end", h.t_end},
                 {"bbox_min", h.bbox_min},
                 {"bbox_max", h.bbox_max},
                 {"max_error", h.max_error},
                 {"error_bound", h.error_bound},
                 {"u_bits", h.u_bits},
                 {"param", paramName(h.param)}};
  j["terms"] = s.terms;
  j["space_bases"] = s.bases;
  j["curves_with_offsets"] = s.curves_with_offsets;
  j["bits_per_vertex_frame"] = bitsPerVertexFrame(s);
  j["frame_interpolation"] = (h.flags & kHeaderFlagFrameInterpolation) != 0;
  j["cuts"] = s.encoded.cuts;
  json chunks = json::array();
  for (const ChunkInfo& c : s.chunks)
    chunks.push_back({{"type", chunkTypeName(c.type)},
                      {"offset", c.offset},
                      {"stored_size", c.stored_size},
                      {"raw_size", c.raw_size},
                      {"compressed", (c.flags & kChunkFlagZstd) != 0}});
  j["chunks"] = chunks;
  const FileBytes& b = s.bytes;
  j["bytes"] = {{"header", b.header},   {"topology", b.topology},         {"curves", b.curves},
                {"parameters", b.parameters}, {"detail", b.detail}, {"motion", b.motion}, {"cuts", b.cuts}, {"coefficients", b.coefficients},
                {"metadata", b.metadata}, {"seek", b.seek},             {"other", b.other},
                {"total", b.total()}};
  json segments = json::array();
  size_t k = 0;
  for (const Segment& seg : s.encoded.segments) {
    while (k < s.chunks.size() && !chunkIsSegment(s.chunks[k].type)) ++k;
    const ChunkInfo* c = k < s.chunks.size() ? &s.chunks[k++] : nullptr;
    segments.push_back({{"t0", seg.t0},
                        {"t1", seg.t1},
                        {"frame_begin", seg.frame_begin},
                        {"frame_end", seg.frame_end},
                        {"terms", seg.terms.size()},
                        {"offset", c ? c->offset : 0},
                        {"bytes", c ? c->totalSize() : 0}});
  }
  j["segments"] = segments;
  // The metadata as JSON if it parses (it should), else as a string.
  json meta = json::parse(s.encoded.metadata_json, nullptr, /*allow_exceptions=*/false);
  j["metadata"] = s.encoded.metadata_json.empty() ? json(nullptr) : (meta.is_discarded() ? json(s.encoded.metadata_json) : meta);
  std::printf("%s\n", j.dump(2, ' ', false, json::error_handler_t::replace).c_str());
}

}  // namespace

void addInfoCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<InfoArgs>();
  CLI::App* sub = app.add_subcommand("info", "Show a .pdeanim file's header, chunks, byte breakdown and segments");
  sub->add_option("file", args->path, "the .pdeanim file")->required();
  sub->add_flag("--json", args->json, "print one JSON object instead of text");
  sub->callback([args, exit_code] {
    Summary s;
    const Status st = summarize(args->path, &s);
    if (!st.ok()) {
      std::fprintf(stderr, "pdeanim info: %s\n", st.toString().c_str());
      *exit_code = 1;
      return;
    }
    if (args->json)
      printJson(s, args->path);
    else
      printText(s, args->path);
    *exit_code = 0;
  });
}

}  // namespace pdeanim::cli
