// The Evaluator's state and every call on it (runtime/evaluate.h is the public face):
// the resolved segments, knot groups and chains, the static per-point data, and the
// bookkeeping a decoder with bounded memory needs (dropping and windowing segments, grid
// segments held two frames at a time, motion knots held for a window of time, triangles
// on demand). runtime/decoder.cpp drives that bookkeeping; tests reach it through
// Evaluator::core(). The implementation is split along its seams:
//   evaluate_static.cpp   the static part: curves, S_b(u_n), offsets, triangles, memory
//   evaluate_resolve.cpp  a segment's terms resolved into chains and knot groups, windows
//   evaluate_kernel.cpp   the per-point kernel at one t (factors, positions, motion, normals)
//   evaluate_grid.cpp     grid segments
//   evaluate_motion.cpp   motion frames and the knots held
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "format/encoded.h"
#include "format/grid_frame_reader.h"
#include "format/pdeanim_format.h"
#include "format/status.h"
#include "runtime/evaluate.h"
#include "runtime/motion.h"

namespace pdeanim {

// 2^(i - 128) for i < 256, by exact doublings and halvings (all normal doubles).
struct Pow2Table {
  double v[256] = {};
  constexpr Pow2Table() {
    double up = 1.0, down = 1.0;
    v[128] = 1.0;
    for (int i = 1; i <= 127; ++i) v[128 + i] = (up *= 2.0);
    for (int i = 1; i <= 128; ++i) v[128 - i] = (down *= 0.5);
  }
};
inline constexpr Pow2Table kPow2Table{};

class EvaluatorCore {
 public:
  // Static part of a file (RandomAccessReader::staticPart(), StreamDecoder::encoded(), or a
  // whole Encoded, whose segments are ignored): header, curves (u, bases), triangles
  // (kept for normals) and motion frames. Validates what it needs (indices, enums) and
  // precomputes S_b(u_n).
  Status initStatic(const Encoded& static_part, const EvaluatorOptions& options = {});
  // Everything at once: initStatic + addSegment for every segment.
  Status init(const Encoded& encoded, const EvaluatorOptions& options = {});

  // Appends the next segment in time order (streaming). HermiteCont terms are resolved
  // against the previously added segment.
  Status addSegment(const Segment& segment);
  // Random access: installs segment `index` (of header.segment_count) out of order;
  // `previous` must be segment index-1 when the segment has HermiteCont terms, or null
  // when that one is loaded (canContinueLoaded).
  Status setSegment(uint32_t index, const Segment& segment, const Segment* previous);
  // Segment index-1 is loaded whole (not windowed), so a continued segment index can
  // resolve against it (prepareSegment with no previous): a continued chain reads only
  // its last pieces, which resolve the same from it as from the decoded segment.
  bool canContinueLoaded(uint32_t index) const {
    return index > 0 && index < segment_count_ && segments_[index - 1].loaded && !segments_[index - 1].curves_windowed &&
           !segments_[index - 1].windowed;
  }

  // A segment made ready apart from the evaluator, so that a thread can load one while
  // others evaluate: prepareSegment / prepareGridSegment only read the evaluator (run them
  // under the lock evaluations share), installSegment then takes a move (under the lock
  // that excludes them). setSegment and setGridSegment are the two in one.
 private:
  struct SegmentData;

 public:
  struct PreparedSegment {
    uint32_t index = UINT32_MAX;
    std::unique_ptr<SegmentData> data;
    PreparedSegment();
    PreparedSegment(PreparedSegment&&) noexcept;
    PreparedSegment& operator=(PreparedSegment&&) noexcept;
    ~PreparedSegment();
    size_t bytes() const;  // what it holds, as memoryBytes() counts it once installed
  };
  // `previous`: segment index-1 when `segment` continues a chain, or null to resolve
  // against the loaded one (canContinueLoaded(index); NotAvailable otherwise).
  Status prepareSegment(uint32_t index, const Segment& segment, const Segment* previous, PreparedSegment* out) const;
  Status prepareGridSegment(uint32_t index, GridFrameReader reader, bool forward_only, PreparedSegment* out) const;
  // Installs *p as segment p->index (replacing what was there) and empties *p.
  void installSegment(PreparedSegment* p);
  // dropSegment, handing what the segment held to the caller (to free it elsewhere).
  PreparedSegment takeSegment(uint32_t index);

  // Random access with bounded memory: frees segment `index` (it evaluates as not
  // available until set again). Not concurrently with evaluate().
  void dropSegment(uint32_t index);
  // Random access with bounded memory: keeps of loaded curve segment `index` only the
  // pieces evaluate(t) reads for t in [t_lo, t_hi] (clamped to the segment), and their
  // knots and values (with the neighbours their slopes need). evaluate(t) there gives the
  // positions of the whole segment bit for bit; elsewhere in the segment it is
  // NotAvailable. Narrows only a segment that holds all its pieces (a no-op for a grid
  // segment); set it again to move the window. Not concurrently with evaluate().
  Status windowSegment(uint32_t index, double t_lo, double t_hi);
  // Segment `index` is loaded and evaluate(t) (t after the time policy) finds its pieces
  // (a curve segment's window holds t, or it has every piece; grid segments: true).
  bool segmentHolds(uint32_t index, double t) const;
  bool segmentLoaded(uint32_t index) const { return index < segment_count_ && segments_[index].loaded; }

  // Random access to a grid segment holding two of its frames at a time instead of all
  // (about 24 bytes per vertex, plus the reader's decompressed residuals): installs
  // segment `index` from `reader` (RandomAccessReader::loadGridSegment). evaluate(t) in it then
  // needs the frames around t decoded: prepareGrid(t) decodes forward from the frames
  // held, or from the segment's first frame when t is before them (a backward seek).
  // The positions are those of setSegment with the whole segment, bit for bit.
  // forward_only: prepareGrid frees the residuals of the frames it has decoded
  // (GridFrameReader::dropDecoded), so a t before the frames held is NotAvailable (set
  // the segment again), as is a t beyond the reader's framesHeld().
  Status setGridSegment(uint32_t index, GridFrameReader reader, bool forward_only = false);
  // Makes evaluate(t) possible in a segment set by setGridSegment (a no-op for any
  // other loaded segment; NotAvailable if t's segment is not loaded). Not concurrently
  // with evaluate(). *decoded (if given): frames decoded by this call.
  Status prepareGrid(double t, uint32_t* decoded = nullptr);

  // Motion knots for random access with bounded memory: the knots that evaluate() reads
  // for t in [t0, t1] (with a knot of margin each side), as [*first, *last].
  void motionKnotsFor(double t0, double t1, uint32_t* first, uint32_t* last) const;
  // Holds only knots [first, last] of `knots` (the file's whole MOTN: knot_count,
  // knot_step and exponents equal to the static part's; RandomAccessReader::loadMotionKnots), or
  // none when first > last. evaluate(t) needing a knot outside them is NotAvailable.
  // The same knot values, so the same transforms bit for bit. Not concurrently with evaluate().
  Status setMotionKnots(const Motion& knots, uint32_t first, uint32_t last);
  // setMotionKnots in two: packMotionKnots only reads the evaluator (any thread, under the
  // lock evaluations share or none), installMotionKnots takes the packed knots over.
  Status packMotionKnots(const Motion& knots, uint32_t first, uint32_t last, PackedKnots* rot, PackedKnots* trans) const;
  void installMotionKnots(PackedKnots* rot, PackedKnots* trans);
  void releaseMotionKnots();
  // The knots held ([first, last]; first > last when none): all of them after initStatic.
  bool motionKnotsHeld(uint32_t* first, uint32_t* last) const;

  // Triangles for normals after an initStatic with options.triangles false: 3 *
  // header.triangle_count indices < vertexCount(). Not concurrently with evaluate().
  Status setTriangles(const std::vector<uint32_t>& triangles);
  bool hasTriangles() const { return has_triangles_; }

  uint32_t vertexCount() const { return vertex_count_; }
  uint32_t segmentCount() const { return segment_count_; }
  double timeStart() const { return t_start_; }
  double timeEnd() const { return t_end_; }
  // t after the time policy: clamped to [timeStart(), timeEnd()], or wrapped first (Loop).
  double policyTime(double t) const;
  // Index of the segment holding t (after the time policy), or -1 if none is loaded.
  int segmentForTime(double t) const;
  bool available(double t) const { return segmentForTime(t) >= 0; }

  // positions: vertexCount()*3 floats, source vertex order. normals (optional, may be
  // null): vertexCount()*3 floats, area-weighted unit vertex normals of the triangles
  // (zero for vertices on no triangle). NotAvailable if t's segment is not loaded.
  // Never writes a non-finite position: a segment whose coefficients could give one (a
  // file outside the spec's value bounds) is refused as Corrupt when it is added.
  Status evaluate(double t, float* positions, float* normals = nullptr) const;
  // The area-weighted unit vertex normals of `positions` (as evaluate() computes them);
  // NotAvailable without triangles.
  Status normalsOf(const float* positions, float* normals) const;
  // Positions of vertices [first, first + count) at t (source vertex order), written at their
  // places in a vertexCount()*3 buffer and nothing else: bit for bit those of evaluate(t).
  // Needs what evaluate(t) needs (NotAvailable otherwise); evaluates the curves that have a
  // vertex in the range when buildCurveSpans() ran, else every curve. Never starts a thread.
  Status evaluateRange(double t, uint32_t first, uint32_t count, float* positions) const;
  // The smallest and largest vertex of each curve, for evaluateRange (8 bytes per curve,
  // in memoryBreakdown().curve_table). Not concurrently with evaluate().
  void buildCurveSpans();
  bool hasCurveSpans() const { return !curve_span_.empty() || curves_.empty(); }
  // Evaluates the curves of segment `segment` at local time tau in [0,1], without the
  // motion frames: the local positions (the encoder's check of its curves).
  Status evaluateSegment(uint32_t segment, double tau, float* positions) const;

  // The time policy can change at any time (not concurrently with evaluate()): it only
  // maps t, nothing resolved depends on it.
  void setTimePolicy(TimePolicy policy) { options_.policy = policy; }
  // The triangles' vertex indices (3 per triangle, as in the file), as held for normals.
  size_t triangleIndexCount() const { return tri16_.size() + tri32_.size(); }
  void copyTriangles(uint32_t* out) const;

  // Bytes held: static per-point data + per-segment resolved terms.
  size_t memoryBytes() const;

  struct GroupPiece;  // evaluate_kernel.cpp: a knot group at one tau

  using MemoryBreakdown = Evaluator::MemoryBreakdown;
  MemoryBreakdown memoryBreakdown() const;

 private:
  struct Resolved {            // one non-chain term with coefficients as doubles
    uint16_t basis;
    TimeKind time;
    double m;
    double c[8];
  };
  // The pieces of the chains of one curve share their knots (the encoder fits them per
  // curve): a group holds the knots once, and evaluate() finds the piece holding tau once
  // per group. A chain joins a group of its curve with the same knots (and, for a
  // continued chain, the same start ratio and previous knot).
  // A windowed segment (windowSegment) holds of each group only pieces [lo, hi]: the knots
  // k_j and its chains' rows j for j in [first, min(K, hi + 1)], first = max(0, lo - 2).
  struct KnotGroup {
    double start_ratio = 1.0;  // continued chains: the slope rescaling of spec 12.6 (HermiteCont)
    uint32_t knot_begin = 0;   // into SegmentData::knots: the upper knots k_1 .. k_K (float M), from k_max(first, 1)
    float prev_lo = 0.0f;      // ValueCont chains: k'_{K'-1} of the previous segment's chain
    uint16_t pieces : 15;      // K (<= kMaxTermsPerAxis)
    uint16_t has_cont : 1;     // start_ratio / prev_lo are set (a continued chain is in the group)
    uint16_t first = 0;        // the first knot and row index held (0 unless windowed)
    uint16_t lo = 1, hi = 0;   // the pieces held (1..K unless windowed)
    KnotGroup() : pieces(0), has_cont(0) {}
    // Knots held before k_first's slot: k_i is knots[knot_begin + i - 1 - shift()] (i >= 1).
    uint32_t shift() const { return first > 0 ? first - 1u : 0u; }
  };
  static_assert(sizeof(KnotGroup) == 24, "a knot group per curve and segment: keep it small");
  // Chain flags.
  static constexpr uint8_t kValue = 1;       // (2.2) a Value (Catmull-Rom) chain: rows of 4 values
  static constexpr uint8_t kCont = 2;        // continues the previous segment's chain
  static constexpr uint8_t kJumps = 4;       // has HermiteJump starts (SegmentData::jump_keys)
  static constexpr uint8_t kLastStored = 8;  // Value chain: its last piece's two values are stored terms
  // Where a chain's rows live: int16, int32 (q * 2^exp), double (the value itself), or
  // U8: per column (value index j) an int32 base and per row a byte, q = base_j + byte
  // (U8S: the same with int16 bases).
  enum class Width : uint8_t { I16 = 0, I32 = 1, F64 = 2, U8 = 3, U8S = 4 };
  // One chain (one basis) of one curve and axis. Its rows, all exact: q * 2^exp is the
  // double the spec defines (every value of the chain on one exponent, the narrowest
  // integer type that holds them all, else doubles).
  //   Hermite: row 0 the start (stored, or the previous chain's last end, whose slopes
  //            are multiplied by the group's start_ratio), row p the end of piece p
  //            (8 values: 4 values, 4 s-slopes).
  //   (U8, U8S: the columns' bases, 4 or 2 bytes each, come right before the rows in q8.)
  //   Value:   row 0 = V_0 (stored, or continued), row i = V_i (4 values); a continued
  //            chain has V'_{K'-1} of the previous segment in the row before row 0 (in a
  //            window, V_{first-1} in the row before row `first`, where `row` points). The
  //            slopes are computed at evaluation, in the same double expressions as
  //            spec 12.6.1 (so exactly the resolved Hermite pieces' values).
  struct ChainData {
    uint8_t basis = 0;
    uint8_t flags = 0;
    Width width = Width::I16;
    int8_t exp = 0;
    uint32_t group = 0;        // into SegmentData::groups
    uint32_t row = 0;          // index of row first's first value (row 0 unless windowed) in q16 / q32 / qd / q8
  };
  // Values a row of chain c (4 Value, 8 Hermite), and where a U8 / U8S chain's bases start in q8.
  static size_t rowSize(const ChainData& c) { return (c.flags & kValue) ? 4 : 8; }
  static size_t u8BasesAt(const ChainData& c) {
    return c.row - ((c.flags & kValue) && (c.flags & kCont) ? 4 : 0) - (c.width == Width::U8S ? 2 : 4) * rowSize(c);
  }
  // The rowSize(c) column bases of a U8 or U8S chain.
  static void u8Bases(const std::vector<uint8_t>& q8, const ChainData& c, int32_t* base);
  // Stores a chain's rows given as integers q (`n` a row; `before` values before row
  // `c->row` points at) in the narrowest exact form of U8S, U8, I16, I32 (the fewest
  // bytes; I16 / I32 on a tie), setting c->width and c->row.
  static void storeRows(const std::vector<int64_t>& q, size_t n, size_t before, ChainData* c, std::vector<uint8_t>* q8,
                        std::vector<int16_t>* q16, std::vector<int32_t>* q32);
  // Per curve-axis its chains [chain_off[ca], chain_off[ca+1]) and extras (empty when
  // there are none).
  struct SegmentData {
    bool loaded = false;
    // Bytes held, by memoryBreakdown's kinds.
    void addMemory(MemoryBreakdown* m) const;
    double t0 = 0, t1 = 0;
    // windowSegment: only tau in [tau_lo, tau_hi] is held (every group's pieces [lo, hi]).
    bool curves_windowed = false;
    double tau_lo = 0, tau_hi = 1;
    bool holdsTau(double tau) const { return !curves_windowed || (tau >= tau_lo && tau <= tau_hi); }
    std::vector<uint32_t> chain_off;   // 3*curve_count + 1, or empty when regular
    std::vector<uint32_t> extra_off;   // 3*curve_count + 1, or empty (no extras)
    std::vector<uint32_t> group_off;   // curve_count + 1: the groups of curve c, or empty when regular
    // Every curve-axis has one chain and every curve one knot group (the reference
    // encoder's segments): chain ca is chain_off[ca] = ca, group c is group_off[c] = c.
    bool regular = false;
    uint32_t chainAt(size_t ca) const { return regular ? static_cast<uint32_t>(ca) : chain_off[ca]; }
    uint32_t groupAt(size_t c) const { return regular ? static_cast<uint32_t>(c) : group_off[c]; }
    std::vector<ChainData> chains;
    std::vector<KnotGroup> groups;
    // The held knots, KnotGroup::knot_begin indexing them: as binary32 in `knots`, or
    // (packKnots, every segment the reference encoder writes: its knots lie on its few
    // source frames) a byte each in knot_idx, into knot_values, the segment's distinct
    // knots in increasing order (so k <= tau exactly when its byte is below the number
    // of knot_values <= tau).
    std::vector<float> knots;
    std::vector<uint8_t> knot_idx;
    std::vector<float> knot_values;
    bool knotsPacked() const { return !knot_values.empty(); }
    float knotValue(size_t j) const { return knotsPacked() ? knot_values[knot_idx[j]] : knots[j]; }
    std::vector<uint8_t> q8;
    std::vector<int16_t> q16;
    std::vector<int32_t> q32;
    std::vector<double> qd;
    std::vector<Resolved> extras;
    // 2.2 jumps (HermiteJump): sorted keys (chain << 32 | piece p), and per key the 8
    // coefficients of the start of piece p.
    std::vector<uint64_t> jump_keys;
    std::vector<double> jump_rows;
    const double* jumpStart(uint32_t chain, uint32_t p) const;
    // Value j of row i (may be -1 for a continued Value chain) of chain c, exactly.
    double value(const ChainData& c, int64_t i, int j) const;
    // Grid segments (spec "Grid segments"): quantized world positions per source frame.
    bool grid = false;
    uint32_t frame_begin = 0, frames = 0;
    double grid_step = 0;
    std::vector<int32_t> grid_q;       // q per frame and value, or (most segments) empty and:
    std::vector<int32_t> grid_base;    // per value (3 per vertex) its smallest q over the frames,
    std::vector<uint16_t> grid_off;    // and per frame and value q - base (the same integers)
    // setGridSegment: grid_q holds `window` (<= 2) frames in two halves, the newest
    // decoded (frame reader.nextFrame() - 1) in half `newest`, the one before in the other.
    bool windowed = false;
    bool forward_only = false;  // prepareGrid drops the decoded frames' residuals
    uint32_t window = 0;
    uint8_t newest = 0;
    GridFrameReader reader;
    // Frame k (relative to frame_begin) of a windowed segment, or null if not held.
    const int32_t* windowFrame(uint32_t k) const;
  };
  struct CurveData {
    uint32_t first_point = 0;  // into chain_ (points of all curves, concatenated)
    uint32_t count = 0;
    uint32_t basis_offset[4] = {0, 0, 0, 0};  // first basis block per axis; [3] = end
    uint32_t offset_start = 0;  // into offsets_ (3*count floats) or off16_, or kNoOffsets
    float offset_scale = 0.0f;  // > 0: the offsets are off16_[i] * offset_scale (exact), else offsets_
  };
  static constexpr uint32_t kNoOffsets = 0xFFFFFFFFu;
  // 2^e for a step exponent e, exactly (std::ldexp(1.0, e)), from a table.
  static double pow2(int8_t e) { return kPow2Table.v[static_cast<int>(e) + 128]; }

  Status initCurves(const Header& header, const std::vector<Curve>& curves, const std::vector<uint32_t>& triangles,
                    const EvaluatorOptions& options);
  Status setMotion(const Motion& motion);
  Status storeTriangles(const std::vector<uint32_t>& triangles);  // indices checked, not the count
  Status resolveSegment(const Segment& segment, const SegmentData* previous, SegmentData* out) const;
  // The held knots into knot_idx / knot_values when they have at most 256 distinct values
  // (else left as binary32), and back (unpackKnots: every knot in `knots`).
  static void packKnots(SegmentData* seg);
  static void unpackKnots(SegmentData* seg);
  // The start A and end E of the piece gp.p of chain `ch` (spec 12.6, 12.6.1), from its
  // rows Q (row 0 at `row0`), in the spec's double expressions.
  template <typename Q, bool kBase>
  static void chainPiece(const SegmentData& seg, uint32_t ch, const GroupPiece& gp, const Q* row0,
                         const int32_t* base, double A[8], double E[8]);
  static void chainPiece(const SegmentData& seg, uint32_t ch, const GroupPiece& gp, double A[8], double E[8]);
  // chainPiece for a Value chain, without branches on the piece.
  template <typename Q, bool kBase>
  static void valuePiece(const ChainData& c, const GroupPiece& gp, const Q* q, const int32_t* base, double A[8],
                         double E[8]);
  // A Value chain's four factors kappa_b = 0 + (A_b h00 + A_{4+b} h10 + E_b h01 + E_{4+b} h11) at gp,
  // as the general path sums them (evaluateCurves' path for curves of one Value chain per axis).
  template <typename Q, bool kBase>
  static void valueFactors(const ChainData& c, const GroupPiece& gp, const Q* q, const int32_t* base, double k[4]);
  static void valueFactors(const SegmentData& seg, const ChainData& c, const GroupPiece& gp, double k[4]);
  // True if every factor kappa of curve-axis ca stays within the bound that keeps every
  // position finite, for any tau (checked once per segment, in resolveSegment).
  static bool factorsBounded(const SegmentData& seg, uint32_t ca, uint32_t extra_begin, uint32_t extra_end);
  int segmentForPolicyTime(double t) const;  // t already through policyTime()
  // Positions of curves [curve_begin, curve_end): the local positions, or with
  // `transforms` (one per motion part) x = M l + o of each vertex's part, fused into the
  // one write per vertex (the same binary32 operations as applyMotion).
  // [v_lo, v_hi): only the vertices in it are written (evaluateRange).
  void evaluateCurves(const SegmentData& seg, double tau, uint32_t curve_begin, uint32_t curve_end,
                      const PartTransform* transforms, float* positions, uint32_t v_lo = 0,
                      uint32_t v_hi = UINT32_MAX) const;
  // evaluateCurves over every curve, split over options_.threads.
  void evaluateAllCurves(const SegmentData& seg, double tau, const PartTransform* transforms,
                         float* positions) const;
  void computeNormals(const float* positions, float* normals) const;
  // Values [lo, min(hi, 3 vertexCount())) only (evaluateRange).
  void evaluateGrid(const SegmentData& seg, double t, float* positions, size_t lo = 0, size_t hi = SIZE_MAX) const;
  // The frame interval k (relative to frame_begin) and weight w of t in a grid segment (spec 12.12).
  static void gridCoordinate(const SegmentData& seg, double t_start, double fps, double t, uint32_t* k, double* w);
  // The frames evaluateGrid reads at t: [*first, *last] (relative).
  void gridFramesFor(const SegmentData& seg, double t, uint32_t* first, uint32_t* last) const;
  // Those frames are at hand: every frame, or (setGridSegment) both in the window.
  bool gridFramesHeld(const SegmentData& seg, double t) const;
  // The frame prepareGrid decodes up to for t (relative): the window [target - 1, target]
  // then holds gridFramesFor's frames.
  uint32_t gridDecodeTarget(const SegmentData& seg, double t) const;
  // The knot interval k motionAt uses at t (it reads knots k-1 .. k+2).
  uint32_t motionInterval(double t) const;
  // evaluate(t) (t after the policy) reads only motion knots that are held.
  bool motionKnotsCover(double t) const;
  Status partTransformsAt(double t, const PartTransform** out) const;

  EvaluatorOptions options_;
  uint32_t vertex_count_ = 0, curve_count_ = 0, segment_count_ = 0;
  double t_start_ = 0, t_end_ = 0;
  double fps_ = 0;                    // knot rate of the motion frames
  std::vector<uint16_t> chain16_;     // vertex index per point, curves concatenated (V <= 2^16), else chain32_
  std::vector<uint32_t> chain32_;
  std::vector<uint16_t> point_part_;  // with motion frames: the part of each point (same order)
  std::vector<CurveData> curves_;
  std::vector<uint32_t> curve_span_;  // buildCurveSpans: per curve its smallest and largest vertex, or empty
  // Per basis block: for a Poly block (block_s0_ 0) the offset into u16_ / u32_ of its
  // points' quantized u, from which evaluate() computes S_1..S_3 (S_0 = 1: k_0 * 1 is k_0
  // exactly, so the float sum is the same without it); for any other kind the offset
  // into s_ of its S_0..S_3 arrays (`count` floats each).
  std::vector<uint32_t> block_start_;
  std::vector<uint8_t> block_s0_;     // per block: 1 if S_0..S_3 are stored in s_
  std::vector<float> s_;              // S_b(u_n) of the blocks that are not Poly
  std::vector<uint16_t> u16_;         // Poly blocks' u_n quantized (u_bits <= 16), else u32_
  std::vector<uint32_t> u32_;
  double u_scale_ = 0;                // u = uq * u_scale_ (spec 12.4)
  // S_1, S_2, S_3 of Poly block `block` at its n points into s (3 n floats): the binary64
  // u, u^2, u^3 of spec 12.4 rounded to binary32, as the stored blocks are.
  void polyBlock(uint32_t block, uint32_t n, float* s) const;
  // Curve cd's offsets as binary32 (3 count: x of every point, then y, then z): in offsets_,
  // or narrow ones converted into scratch; null if it has none.
  const float* curveOffsets(const CurveData& cd, float* scratch) const;
  std::vector<float> offsets_;        // dequantized static offsets of the curves that have them, or:
  std::vector<int16_t> off16_;        // their q, when every q of the curve fits 16 bits and q 2^e is exact in binary32
  std::vector<uint16_t> tri16_;       // triangles when every index fits 16 bits, else tri32_
  std::vector<uint32_t> tri32_;
  uint32_t triangle_count_ = 0;       // the header's
  bool has_triangles_ = false;        // tri16_/tri32_ hold the triangles (options.triangles or setTriangles)
  std::vector<SegmentData> segments_;
  Motion motion_;                     // empty: positions are the curves'; its rot/trans are in rot_/trans_
  PackedKnots rot_, trans_;           // the motion knots (the same values), when motion_'s are released
  uint32_t added_ = 0;                // segments appended by addSegment
  uint32_t max_curve_points_ = 0;
};

// Helpers the evaluate_*.cpp files share.
namespace evaluate_detail {

constexpr uint32_t kMaxBasesPerAxis = 8;  // note: also a decoder limit in the spec
constexpr uint32_t kMaxTermsPerAxis = 1024;  // as format Limits::max_terms_per_curve_axis

inline Status corrupt(const std::string& what) { return Status(ErrorCode::Corrupt, what); }

// Never a non-finite position (spec §9 "Value bounds"). |w| <= |offset| + sum over <= 8 bases of
// sum_b |kappa_b| |S_b| with |S_b| <= 1, so positions are finite in binary32 if every
// factor kappa is at most 2^100 for every tau (offsets are at most 2^64, the spec's
// value bound). Files within the spec's value bounds (|c| <= 2^64) stay far below that;
// only a hostile file gets there (Hermite slopes rescaled across extreme knot spacings,
// or values beyond the bounds handed to the Evaluator without the reader's checks).
constexpr double kMaxFactor = 1.2676506002282294e30;  // 2^100
constexpr double kMaxOffset = 1.8446744073709552e19;  // 2^64

// k_i of a group's knots (k_0 = 0): the binary64 of the f32 M; `shift` knots k_1.. are
// not held (a window: KnotGroup::shift()).
// knots: a float pointer or a PackedKnots.
template <typename K>
inline double knotAt(const K& knots, uint32_t i, uint32_t shift = 0) {
  return i == 0 ? 0.0 : static_cast<double>(knots[i - 1 - shift]);
}

// A group's packed knots (SegmentData::knot_idx from its knot_begin, and knot_values).
struct PackedKnotRef {
  const uint8_t* idx;
  const float* values;
  float operator[](size_t j) const { return values[idx[j]]; }
};

// The piece holding tau: the first whose upper knot is above tau, or the last (which
// also holds tau = 1). Knots strictly increase (resolveSegment checks it), so that index
// is the number of knots below the last that are at or below tau (`at_or_below(knot)`):
// found by a binary search whose steps depend only on the piece count (no branch on the
// data, so a random tau mispredicts none), the index std::upper_bound gives.
template <typename K, typename AtOrBelow>
inline uint32_t bisectPieces(const K* knots, uint32_t pieces, AtOrBelow at_or_below) {
  uint32_t len = pieces - 1;  // knots searched
  if (len == 0) return 1;
  const K* base = knots;
  while (len > 1) {
    const uint32_t half = len / 2;
    base = at_or_below(base[half]) ? base + half : base;
    len -= half;
  }
  return 1 + static_cast<uint32_t>(base - knots) + (at_or_below(*base) ? 1u : 0u);
}

inline uint32_t findPiece(const float* knots, uint32_t pieces, double tau) {
  return bisectPieces(knots, pieces, [tau](float k) { return static_cast<double>(k) <= tau; });
}

// findPiece over packed knots: `below` is the number of the segment's knot_values <= tau,
// so a knot is <= tau exactly when its byte is below it.
inline uint32_t findPiecePacked(const uint8_t* idx, uint32_t pieces, uint32_t below) {
  return bisectPieces(idx, pieces, [below](uint8_t b) { return b < below; });
}

// tau of t in a segment, as evaluate() computes it.
template <typename S>
inline double segmentTau(const S& seg, double t) {
  return seg.t1 > seg.t0 ? (t - seg.t0) / (seg.t1 - seg.t0) : 0.0;
}
// The time evaluate() hands evaluateGrid for t in `seg` (through tau).
template <typename S>
inline double gridTime(const S& seg, double t) {
  return seg.t0 + segmentTau(seg, t) * (seg.t1 - seg.t0);
}

}  // namespace evaluate_detail

}  // namespace pdeanim
