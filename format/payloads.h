// pdeanim format (internal) — the raw (uncompressed) payload of each chunk type, coded in
// format/chunk_<type>.cpp
// (spec/pdeanim-format.md, one section per chunk). Encoders take valid data
// (validateEncoded); decoders take untrusted bytes and check every count against the
// limits and the bytes left before allocating. Decoders check only what the byte layout
// depends on (enum values that decide which fields follow, counts, exact payload size);
// the semantic checks are validate.h's, which the reader runs right after.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "format/pdeanim_format.h"
#include "format/q_coding.h"

namespace pdeanim {

constexpr size_t kHeadPayloadSize = 84;
constexpr uint8_t kTopoMethodDelta = 0;  // "Topology_Method" 0: delta + zigzag varints
constexpr uint8_t kTopoMethodMeshopt = 1;  // "Topology_Method" 1 (2.2): meshoptimizer's index codec
// "Meshopt_Header": the first byte of meshoptimizer's index-buffer stream, 0xe0 | version;
// 2.2 defines version 1 only (EXT_meshopt_compression "triangles" mode).
constexpr uint8_t kTopoMeshoptHeader = 0xe1;
constexpr size_t kTopoMeshoptTail = 16;  // the stream ends with its 16-byte codeaux table
constexpr size_t kSeekEntrySize = 28;
constexpr size_t kSegmentFixedSize = 24;  // t0, t1, frame_begin, frame_end
constexpr size_t kMinTermBytes = 2;       // basis and time kind (a HermiteCont term has nothing else)
// (q values take 0 bytes each when all are zero: "Q_Bytes" 0.)

void encodeHead(const Header& header, std::vector<uint8_t>* out);
Status decodeHead(const uint8_t* p, size_t size, Header* out);

// "Topology_Method" 0.
void encodeTopo(const std::vector<uint32_t>& triangles, std::vector<uint8_t>* out);
// "Topology_Method" 1. meshoptimizer's encoder may rotate a triangle's corners (it keeps
// the orientation), so the stream need not decode to `triangles`: false (and *out
// unchanged) unless it decodes to exactly them.
bool encodeTopoMeshopt(const std::vector<uint32_t>& triangles, std::vector<uint8_t>* out);
// meshopt_allowed: the file is 2.2 or later ("Topology_Method" 1 is Corrupt before).
Status decodeTopo(const uint8_t* p, size_t size, const Header& header, bool meshopt_allowed,
                  std::vector<uint32_t>* out, uint8_t* method_out = nullptr);

// Chains and space bases ('CRVS'); fills vertices and bases of header.curve_count curves.
// With `triangles` (2.2, header flag kHeaderFlagNeighbourChains) the chain steps are
// ranks among each vertex's unvisited mesh neighbours; without, vertex deltas.
// `triangles` must be valid (every index < vertex_count: validateTriangles).
void encodeCurves(const std::vector<Curve>& curves, std::vector<uint8_t>* out);
void encodeCurves(const std::vector<Curve>& curves, const std::vector<uint32_t>* triangles, uint32_t vertex_count,
                  std::vector<uint8_t>* out);
Status decodeCurves(const uint8_t* p, size_t size, const Header& header, const Limits& limits,
                    std::vector<Curve>* out);
Status decodeCurves(const uint8_t* p, size_t size, const Header& header, const Limits& limits,
                    const std::vector<uint32_t>* triangles, std::vector<Curve>* out);

// The distinct mesh neighbours of every vertex (the vertices sharing a triangle with it,
// itself excluded), ascending: neighbours of v are list[begin[v] .. begin[v+1]).
struct MeshNeighbours {
  std::vector<uint32_t> begin, list;
};
MeshNeighbours meshNeighbours(const std::vector<uint32_t>& triangles, uint32_t vertex_count);

// Param kinds and quantized u ('PARM'); curves already hold their vertices.
void encodeParams(const std::vector<Curve>& curves, std::vector<uint8_t>* out);
Status decodeParams(const uint8_t* p, size_t size, std::vector<Curve>* curves);

// Detail layer ('DETL'): offsets and offset_exp; curves already hold their vertices.
void encodeDetail(const std::vector<Curve>& curves, std::vector<uint8_t>* out);
Status decodeDetail(const uint8_t* p, size_t size, std::vector<Curve>* curves);

// Motion frames ('PART': part count, pivots, vertex parts; 'MOTN': knot values).
// With `curves` (2.2, header flag kHeaderFlagChainOrderParts) "Vertex_Parts" follows
// the chains' point order as run flags; without, vertex order. `curves` must be a
// validated permutation of the vertices (validateChains).
void encodeParts(const Motion& motion, std::vector<uint8_t>* out);
void encodeParts(const Motion& motion, const std::vector<Curve>* curves, std::vector<uint8_t>* out);
Status decodeParts(const uint8_t* p, size_t size, const Header& header, Motion* out);
Status decodeParts(const uint8_t* p, size_t size, const Header& header, const std::vector<Curve>* curves, Motion* out);
// 'MOTN' with varint residuals (the 2.0 layout) or (2.2) range coded ("Motion_Coding" 3,
// motion_coding.h). The writer stores whichever chunk is smaller.
// (2.4) Rans: "Motion_Coding" 4, "Motion_Rans".
enum class MotionCoding : uint8_t { Varints, Stream, Rans };
void encodeMotion(const Motion& motion, std::vector<uint8_t>* out);
void encodeMotion(const Motion& motion, MotionCoding coding, std::vector<uint8_t>* out);
// motion_stream_allowed: the file is 2.2 or later ("Motion_Coding" 3 is Corrupt before).
// *used_motion_stream (if given): whether the chunk held a "Motion_Stream".
// buffers (range_coder.h DecodeBuffers): what a "Motion_Stream" decode reuses from one
// call to the next, or null.
struct DecodeBuffers;
// motion_rans_allowed: the file is 2.4 or later ("Motion_Coding" 4 is Corrupt before);
// *used_motion_rans (if given): whether the chunk held a "Motion_Rans".
Status decodeMotion(const uint8_t* p, size_t size, const Header& header, Motion* motion,
                    bool motion_stream_allowed = false, bool* used_motion_stream = nullptr,
                    const Limits& limits = Limits(), DecodeBuffers* buffers = nullptr,
                    bool motion_rans_allowed = false, bool* used_motion_rans = nullptr);

// Clip cuts ('CUTS', 2.3): frames f, each a jump between source frames f and f + 1 (none
// is a valid list); that they increase and lie before the last frame is validateCuts'.
void encodeCuts(const std::vector<uint32_t>& cuts, std::vector<uint8_t>* out);
Status decodeCuts(const uint8_t* p, size_t size, const Header& header, std::vector<uint32_t>* out);

// 'SEGM' with its q values as byte planes (the 2.0 layout), or (2.1) range coded
// ("Q_Bytes" kQBytesCoded, q_coding.h). The writer stores whichever chunk is smaller.
enum class QCoding : uint8_t { Planes, Coded };
constexpr uint8_t kQBytesCoded = 5;
void encodeSegment(const Segment& segment, std::vector<uint8_t>* out);
void encodeSegment(const Segment& segment, QCoding coding, std::vector<uint8_t>* out);
// Grid segments ('SEGG').
void encodeGridSegment(const Segment& segment, std::vector<uint8_t>* out);
// Every residual of the segment's predictor fits an int32 (checked before writing).
bool gridResidualsFit(const Segment& segment, uint32_t vertex_count);
Status decodeGridSegment(const uint8_t* p, size_t size, const Header& header, Segment* out);
// version_minor: the file's minor version (versionMinor(); 0 for 1.0): "Q_Bytes" 5 is
// Corrupt before 2.1, time kind HermiteJump before 2.2.
// *used_q_stream (if given): whether the chunk held a "Q_Stream". buffers: as decodeMotion's.
Status decodeSegment(const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits, uint16_t version_minor,
                     Segment* out, bool* used_q_stream = nullptr, DecodeBuffers* buffers = nullptr);

// Shared by the 'SEGM' and (2.2) 'SEGR' codings: "Q_Prediction" (per term the index of
// the term it is predicted from, or -1), the stored residuals (coefficient-major), the
// "Q_Context" inputs, and the inverse; the fixed part and "Term_Counts" of a payload
// (term_offsets filled, terms not allocated; *total_terms their sum).
class ByteReader;
std::vector<int64_t> hermitePredictors(const Segment& s);
std::vector<int32_t> qResiduals(const Segment& s, const std::vector<int64_t>& pred, bool all_slots = true);
std::vector<QTermInfo> qTermInfo(const Segment& s, const std::vector<int64_t>& pred);
void setQFromResiduals(const std::vector<int32_t>& res, const std::vector<int64_t>& pred, Segment* s);
Status decodeSegmentCounts(ByteReader* r, const uint8_t* p, size_t size, uint32_t curve_count, const Limits& limits,
                           Segment* s, uint64_t* total_terms);

void encodeSeek(const std::vector<SeekEntry>& entries, std::vector<uint8_t>* out);
Status decodeSeek(const uint8_t* p, size_t size, const Header& header, std::vector<SeekEntry>* out);

}  // namespace pdeanim
