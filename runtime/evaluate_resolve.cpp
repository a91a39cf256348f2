// The Evaluator's segments: resolving a segment's terms into chains and knot groups (spec
// §12.6, §12.6.1), windows of a segment, and the segment that holds t.
#include "runtime/evaluate_internal.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>

namespace pdeanim {

using namespace evaluate_detail;

namespace {

// The narrowest exact form of a chain's values (all finite): one exponent e with every
// v = q 2^e for an integer q, q in int16 (width 0) or int32 (width 1); else width 2
// (the doubles themselves, e = 0). Exact either way: q 2^e is v bit for bit.
// q * 2^e exactly (std::ldexp's value): a product with an exact power of two is exact while
// the result stays normal, which |q| < 2^31 and |e| <= 128 guarantee.
inline double scaled(double q, int e) { return e >= -128 && e <= 127 ? q * kPow2Table.v[e + 128] : std::ldexp(q, e); }
inline double coefOf(const Term& t, int j) { return scaled(static_cast<double>(t.q[j]), t.stepExp(j)); }

void choosePacking(const std::vector<double>& v, int* width, int* exp) {
  int lo = INT_MAX, hi = INT_MIN;
  for (double x : v) {
    if (x == 0.0) continue;
    // |x| = m 2^b with m the binary64 significand as an integer (the hidden bit included
    // for a normal x); lo is the exponent of its lowest set bit, |x| < 2^e.
    uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const int field = static_cast<int>((bits >> 52) & 0x7FF);
    const uint64_t frac = bits & ((uint64_t{1} << 52) - 1);
    const uint64_t m = field ? frac | (uint64_t{1} << 52) : frac;
    const int b = field ? field - 1075 : -1074;
    const int e = b + 64 - __builtin_clzll(m);
    lo = std::min(lo, b + __builtin_ctzll(m));
    hi = std::max(hi, e);
  }
  *width = 2;
  *exp = 0;
  if (lo == INT_MAX) {  // all zero
    *width = 0;
  } else if (lo >= -128 && lo <= 127) {  // kPow2Table's range
    if (hi - lo <= 15) *width = 0, *exp = lo;  // |q| < 2^15
    else if (hi - lo <= 31) *width = 1, *exp = lo;
  }
}

}  // namespace

Status EvaluatorCore::resolveSegment(const Segment& segment, const SegmentData* previous, SegmentData* out) const {
  if (segment.grid) {
    const uint64_t frames = uint64_t(segment.frame_end) - segment.frame_begin + 1;
    if (segment.frame_end < segment.frame_begin || segment.grid_q.size() != frames * 3 * vertex_count_ ||
        !(segment.grid_step >= kGridMinStep && segment.grid_step <= kGridMaxStep))
      return corrupt("grid segment does not match the vertices");
    if (!std::isfinite(segment.t0) || !std::isfinite(segment.t1) || segment.t1 < segment.t0)
      return corrupt("segment has a bad time range");
    for (int32_t q : segment.grid_q)
      if (q > kGridMaxQ || q < -kGridMaxQ) return corrupt("a grid value exceeds 2^30 in magnitude");
    *out = SegmentData();
    out->t0 = segment.t0;
    out->t1 = segment.t1;
    out->grid = true;
    out->frame_begin = segment.frame_begin;
    out->frames = static_cast<uint32_t>(frames);
    out->grid_step = segment.grid_step;
    // Per value (vertex and axis) a base and 16-bit offsets when every value's range over
    // the segment's frames fits (positions move little next to their step), else int32.
    const size_t n = 3 * static_cast<size_t>(vertex_count_);
    std::vector<int32_t> lo(n, INT32_MAX), hi(n, INT32_MIN);
    for (size_t f = 0; f < frames; ++f)
      for (size_t i = 0; i < n; ++i) {
        const int32_t q = segment.grid_q[f * n + i];
        lo[i] = std::min(lo[i], q);
        hi[i] = std::max(hi[i], q);
      }
    bool fits = true;
    for (size_t i = 0; i < n; ++i) fits &= static_cast<int64_t>(hi[i]) - lo[i] <= 0xFFFF;
    if (fits && frames > 2) {  // smaller from 3 frames on
      out->grid_base = lo;
      out->grid_off.resize(segment.grid_q.size());
      for (size_t f = 0; f < frames; ++f)
        for (size_t i = 0; i < n; ++i) out->grid_off[f * n + i] = static_cast<uint16_t>(segment.grid_q[f * n + i] - lo[i]);
    } else {
      out->grid_q = segment.grid_q;
    }
    out->loaded = true;
    return Status();
  }
  if (previous && previous->grid && segmentContinues(segment)) return corrupt("Cont term after a grid segment");
  if (previous && previous->curves_windowed)
    return Status(ErrorCode::InvalidArgument, "the previous segment is windowed (windowSegment): its last pieces are not held");
  if (curves_.size() != curve_count_)
    return Status(ErrorCode::InvalidArgument, "this Evaluator was built without curves (options.curves): grid segments only");
  if (segment.term_offsets.size() != 3 * static_cast<size_t>(curve_count_) + 1 || segment.term_offsets[0] != 0 ||
      segment.term_offsets.back() != segment.terms.size())
    return corrupt("segment term offsets do not match the curves");
  if (!std::isfinite(segment.t0) || !std::isfinite(segment.t1) || segment.t1 < segment.t0)
    return corrupt("segment has a bad time range");
  *out = SegmentData();
  out->t0 = segment.t0;
  out->t1 = segment.t1;
  out->chain_off.assign(3 * static_cast<size_t>(curve_count_) + 1, 0);
  out->group_off.assign(static_cast<size_t>(curve_count_) + 1, 0);
  std::vector<uint32_t> extra_off(3 * static_cast<size_t>(curve_count_) + 1, 0);
  const double d = segment.t1 - segment.t0;
  const double d_prev = previous ? previous->t1 - previous->t0 : 0.0;
  std::vector<double> rows;    // the chain being built: its values, exactly
  std::vector<int64_t> q;      // as integers (q 2^exp)
  std::vector<float> knots;    // and its knots
  std::vector<const Term*> ends[kMaxBasesPerAxis];   // per basis of a curve-axis: its knots (knot = Term::m)
  std::vector<const Term*> jumps[kMaxBasesPerAxis];  // per end: the HermiteJump before it, or null
  for (uint32_t c = 0; c < curve_count_; ++c) {
    const uint32_t curve_groups = static_cast<uint32_t>(out->groups.size());
    out->group_off[c] = curve_groups;
    for (uint32_t a = 0; a < 3; ++a) {
      const uint32_t ca = 3 * c + a;
      const uint32_t begin = segment.term_offsets[ca], end = segment.term_offsets[ca + 1];
      if (end < begin || end - begin > kMaxTermsPerAxis) return corrupt("bad term count");
      const uint32_t nb = curves_[c].basis_offset[a + 1] - curves_[c].basis_offset[a];
      out->chain_off[ca] = static_cast<uint32_t>(out->chains.size());
      extra_off[ca] = static_cast<uint32_t>(out->extras.size());
      // Chain terms form one chain per basis, in order: a start, then its knots.
      const Term* starts[kMaxBasesPerAxis] = {};
      for (uint32_t b = 0; b < kMaxBasesPerAxis; ++b) ends[b].clear(), jumps[b].clear();
      const Term* pending_jump[kMaxBasesPerAxis] = {};
      for (uint32_t i = begin; i < end; ++i) {
        const Term& t = segment.terms[i];
        if (t.basis >= nb) return corrupt("term basis index out of range");
        if (!timeKindDefined(static_cast<uint8_t>(t.time)) || !std::isfinite(t.m) || t.m < 0)
          return corrupt("bad term time kind or M");
        switch (t.time) {
          case TimeKind::HermiteStart:
          case TimeKind::HermiteCont:
          case TimeKind::ValueStart:
          case TimeKind::ValueCont:
            if (starts[t.basis]) return corrupt("two chain starts for one curve, axis and basis");
            starts[t.basis] = &t;
            break;
          case TimeKind::HermiteEnd:
          case TimeKind::ValueKnot: {
            if (!starts[t.basis]) return corrupt("chain knot term before its chain start");
            if (timeKindIsValue(starts[t.basis]->time) != timeKindIsValue(t.time))
              return corrupt("a chain mixes Hermite and Value terms");
            const float knot = ends[t.basis].empty() ? 0.0f : ends[t.basis].back()->m;
            if (!(t.m > knot) || t.m > 1.0f) return corrupt("Hermite knots not increasing in (0, 1]");
            ends[t.basis].push_back(&t);
            jumps[t.basis].push_back(pending_jump[t.basis]);
            pending_jump[t.basis] = nullptr;
            break;
          }
          case TimeKind::HermiteJump:
            if (ends[t.basis].empty() || pending_jump[t.basis])
              return corrupt("HermiteJump term not between two HermiteEnd terms of its chain");
            pending_jump[t.basis] = &t;
            break;
          default: {
            Resolved r;
            r.basis = t.basis;
            r.time = t.time;
            r.m = t.m;
            for (int j = 0; j < 8; ++j) r.c[j] = coefOf(t, j);
            out->extras.push_back(r);
            break;
          }
        }
      }
      for (uint32_t basis = 0; basis < nb; ++basis) {
        if (!starts[basis]) continue;
        const std::vector<const Term*>& chain_ends = ends[basis];
        if (chain_ends.empty() || chain_ends.back()->m != 1.0f) return corrupt("Hermite chain does not end at knot 1");
        if (pending_jump[basis]) return corrupt("HermiteJump term not between two HermiteEnd terms of its chain");
        const uint32_t K = static_cast<uint32_t>(chain_ends.size());
        const uint32_t chain_index = static_cast<uint32_t>(out->chains.size());
        ChainData cd;
        cd.basis = static_cast<uint8_t>(basis);
        const TimeKind start_kind = starts[basis]->time;
        const bool value = timeKindIsValue(start_kind);
        const bool cont = timeKindIsCont(start_kind);
        cd.flags = static_cast<uint8_t>((value ? kValue : 0) | (cont ? kCont : 0));
        const size_t n = value ? 4 : 8;  // values a row
        rows.clear();
        double ratio = 1.0;
        float prev_lo = 0.0f;
        if (cont) {
          // The chain's start continues the previous segment's chain of this curve, axis and basis.
          if (!previous) return Status(ErrorCode::NotAvailable, "HermiteCont term needs the previous segment");
          const ChainData* pc = nullptr;
          for (uint32_t k = previous->chainAt(ca); k < previous->chainAt(ca + 1); ++k)
            if (previous->chains[k].basis == basis) pc = &previous->chains[k];
          if (!pc || ((pc->flags & kValue) != 0) != value)
            return corrupt("a Cont term without a chain of its kind in the previous segment");
          if (value && !(pc->flags & kLastStored))
            return corrupt("ValueCont after a chain whose last piece is not stored in its segment");
          const KnotGroup& pg = previous->groups[pc->group];
          const uint32_t last = pg.pieces;  // K'
          auto pk = [previous, &pg](uint32_t j) { return previous->knotValue(pg.knot_begin + j); };  // k'_{j+1}
          const double prev_len = (pk(last - 1) - (last >= 2 ? static_cast<double>(pk(last - 2)) : 0.0)) * d_prev;
          ratio = prev_len > 0 ? static_cast<double>(chain_ends[0]->m) * d / prev_len : 0.0;
          prev_lo = last >= 2 ? pk(last - 2) : 0.0f;
          if (value)  // V'_{K'-1}, then V_0 = V'_{K'}
            for (int64_t i : {int64_t(last) - 1, int64_t(last)})
              for (int b = 0; b < 4; ++b) rows.push_back(previous->value(*pc, i, b));
          else  // the previous chain's last end (its slopes rescaled at evaluation)
            for (int j = 0; j < 8; ++j) rows.push_back(previous->value(*pc, last, j));
        } else {
          for (size_t j = 0; j < n; ++j) rows.push_back(coefOf(*starts[basis], static_cast<int>(j)));
        }
        knots.clear();
        for (uint32_t e = 0; e < K; ++e) {
          const Term* t = chain_ends[e];
          knots.push_back(t->m);
          for (size_t j = 0; j < n; ++j) rows.push_back(coefOf(*t, static_cast<int>(j)));
          if (!value && jumps[basis][e]) {  // piece e+1 starts from the jump's coefficients
            cd.flags |= kJumps;
            out->jump_keys.push_back(static_cast<uint64_t>(chain_index) << 32 | (e + 1));
            for (int j = 0; j < 8; ++j) out->jump_rows.push_back(coefOf(*jumps[basis][e], j));
          }
        }
        if (value && (K >= 2 || start_kind == TimeKind::ValueStart)) cd.flags |= kLastStored;
        // The chain's knot group: one of its curve's with the same knots (and start).
        uint32_t g = static_cast<uint32_t>(out->groups.size());
        for (uint32_t i = curve_groups; i < out->groups.size(); ++i) {
          KnotGroup& kg = out->groups[i];
          if (kg.pieces != K || !std::equal(knots.begin(), knots.end(), out->knots.begin() + kg.knot_begin)) continue;
          if (cont && kg.has_cont &&
              (std::memcmp(&kg.start_ratio, &ratio, sizeof ratio) != 0 || std::memcmp(&kg.prev_lo, &prev_lo, sizeof prev_lo) != 0))
            continue;
          g = i;
          break;
        }
        if (g == out->groups.size()) {
          KnotGroup kg;
          kg.knot_begin = static_cast<uint32_t>(out->knots.size());
          kg.pieces = K;
          kg.hi = static_cast<uint16_t>(K);  // K <= kMaxTermsPerAxis
          out->knots.insert(out->knots.end(), knots.begin(), knots.end());
          out->groups.push_back(kg);
        }
        if (cont && !out->groups[g].has_cont) {
          out->groups[g].start_ratio = ratio;
          out->groups[g].prev_lo = prev_lo;
          out->groups[g].has_cont = true;
        }
        cd.group = g;
        // The rows, in the narrowest exact form.
        int width = 0, exp = 0;
        choosePacking(rows, &width, &exp);
        cd.width = static_cast<Width>(width);
        cd.exp = static_cast<int8_t>(exp);
        const size_t skip = value && cont ? 4 : 0;  // row 0 follows V'_{K'-1}
        if (cd.width == Width::F64) {
          cd.row = static_cast<uint32_t>(out->qd.size() + skip);
          out->qd.insert(out->qd.end(), rows.begin(), rows.end());
        } else {
          // Most chains' values span little: per column a base and a byte a value, when
          // that is smaller.
          q.clear();
          for (double v : rows) q.push_back(static_cast<int64_t>(scaled(v, -exp)));
          storeRows(q, n, skip, &cd, &out->q8, &out->q16, &out->q32);
        }
        out->chains.push_back(cd);
      }
      if (!factorsBounded(*out, ca, extra_off[ca], static_cast<uint32_t>(out->extras.size())))
        return corrupt("curve " + std::to_string(c) + " axis " + std::to_string(a) +
                       ": the coefficients could give a position outside float32 range (not a valid file)");
    }
  }
  out->chain_off.back() = static_cast<uint32_t>(out->chains.size());
  out->group_off.back() = static_cast<uint32_t>(out->groups.size());
  bool regular = out->chains.size() == 3 * static_cast<size_t>(curve_count_) && out->groups.size() == curve_count_;
  for (size_t i = 0; regular && i < out->chain_off.size(); ++i) regular = out->chain_off[i] == i;
  for (size_t i = 0; regular && i < out->group_off.size(); ++i) regular = out->group_off[i] == i;
  if (regular) {  // 16 bytes a curve less
    out->regular = true;
    out->chain_off = std::vector<uint32_t>();
    out->group_off = std::vector<uint32_t>();
  }
  extra_off.back() = static_cast<uint32_t>(out->extras.size());
  if (!out->extras.empty()) out->extra_off = std::move(extra_off);
  if (out->q16.size() > UINT32_MAX / 2 || out->q32.size() > UINT32_MAX / 2 || out->qd.size() > UINT32_MAX / 2 ||
      out->q8.size() > UINT32_MAX / 2)
    return Status(ErrorCode::LimitExceeded, "segment too large for the evaluator");
  out->q8.shrink_to_fit();
  out->q16.shrink_to_fit();
  out->q32.shrink_to_fit();
  out->qd.shrink_to_fit();
  if (options_.packed_knots) packKnots(out);
  else out->knots.shrink_to_fit();
  out->chains.shrink_to_fit();
  out->groups.shrink_to_fit();
  out->loaded = true;
  return Status();
}

void EvaluatorCore::packKnots(SegmentData* seg) {
  // The distinct knots through a small open-addressed table on their bits (a segment's
  // load pays this per knot: no sort of them all), given up beyond 256.
  constexpr uint32_t kSlots = 1024, kEmpty = 0xFFFFFFFFu;  // knots are > 0: never these bits
  uint32_t bits[kSlots], slot_index[kSlots];
  std::fill(bits, bits + kSlots, kEmpty);
  std::vector<float> values;
  auto slotOf = [&bits](uint32_t b) {
    uint32_t h = (b * 2654435761u) >> 22;  // 10 bits
    while (bits[h] != kEmpty && bits[h] != b) h = (h + 1) & (kSlots - 1);
    return h;
  };
  for (float k : seg->knots) {
    uint32_t b;
    std::memcpy(&b, &k, sizeof b);
    const uint32_t h = slotOf(b);
    if (bits[h] == kEmpty) {
      if (values.size() == 256) {
        seg->knots.shrink_to_fit();
        return;
      }
      bits[h] = b;
      values.push_back(k);
    }
  }
  if (values.empty()) return;
  std::sort(values.begin(), values.end());
  for (uint32_t i = 0; i < values.size(); ++i) {
    uint32_t b;
    std::memcpy(&b, &values[i], sizeof b);
    slot_index[slotOf(b)] = i;
  }
  seg->knot_idx.resize(seg->knots.size());
  for (size_t j = 0; j < seg->knots.size(); ++j) {
    uint32_t b;
    std::memcpy(&b, &seg->knots[j], sizeof b);
    seg->knot_idx[j] = static_cast<uint8_t>(slot_index[slotOf(b)]);
  }
  seg->knot_values = std::move(values);
  seg->knots = std::vector<float>();
}

void EvaluatorCore::unpackKnots(SegmentData* seg) {
  if (!seg->knotsPacked()) return;
  seg->knots.resize(seg->knot_idx.size());
  for (size_t j = 0; j < seg->knot_idx.size(); ++j) seg->knots[j] = seg->knot_values[seg->knot_idx[j]];
  seg->knot_idx = std::vector<uint8_t>();
  seg->knot_values = std::vector<float>();
}

double EvaluatorCore::SegmentData::value(const ChainData& c, int64_t i, int j) const {
  const int64_t at = static_cast<int64_t>(c.row) + (i - groups[c.group].first) * ((c.flags & kValue) ? 4 : 8) + j;
  switch (c.width) {
    case Width::U8:
    case Width::U8S: {
      int32_t base[8];
      u8Bases(q8, c, base);
      return static_cast<double>(base[j] + static_cast<int32_t>(q8[static_cast<size_t>(at)])) * pow2(c.exp);
    }
    case Width::I16: return q16[static_cast<size_t>(at)] * pow2(c.exp);
    case Width::I32: return q32[static_cast<size_t>(at)] * pow2(c.exp);
    case Width::F64: break;
  }
  return qd[static_cast<size_t>(at)];
}

void EvaluatorCore::u8Bases(const std::vector<uint8_t>& q8, const ChainData& c, int32_t* base) {
  const uint8_t* b = q8.data() + u8BasesAt(c);
  const size_t n = rowSize(c);
  if (c.width == Width::U8S) {
    int16_t b16[8];
    std::memcpy(b16, b, 2 * n);
    for (size_t j = 0; j < n; ++j) base[j] = b16[j];
  } else {
    std::memcpy(base, b, 4 * n);
  }
}

void EvaluatorCore::storeRows(const std::vector<int64_t>& q, size_t n, size_t before, ChainData* c,
                          std::vector<uint8_t>* q8, std::vector<int16_t>* q16, std::vector<int32_t>* q32) {
  int64_t lo[8], hi[8];
  for (size_t j = 0; j < n; ++j) lo[j] = INT64_MAX, hi[j] = INT64_MIN;
  bool fits16 = true, fits8 = true, bases16 = true;
  const size_t col = n - 1;  // n is 4 or 8: i % n
  for (size_t i = 0; i < q.size(); ++i) {
    lo[i & col] = std::min(lo[i & col], q[i]);
    hi[i & col] = std::max(hi[i & col], q[i]);
    fits16 &= q[i] >= INT16_MIN && q[i] <= INT16_MAX;
  }
  for (size_t j = 0; j < n && !q.empty(); ++j) {
    fits8 &= hi[j] - lo[j] <= 255;
    bases16 &= lo[j] >= INT16_MIN && lo[j] <= INT16_MAX;
  }
  const size_t bytes_u8 = (bases16 ? 2 : 4) * n + q.size(), bytes_int = (fits16 ? 2 : 4) * q.size();
  if (fits8 && !q.empty() && bytes_u8 < bytes_int) {
    c->width = bases16 ? Width::U8S : Width::U8;
    for (size_t j = 0; j < n; ++j) {
      uint8_t b[4];
      const int32_t b32 = static_cast<int32_t>(lo[j]);
      const int16_t b16 = static_cast<int16_t>(lo[j]);
      if (bases16) std::memcpy(b, &b16, 2);
      else std::memcpy(b, &b32, 4);
      q8->insert(q8->end(), b, b + (bases16 ? 2 : 4));
    }
    c->row = static_cast<uint32_t>(q8->size() + before);
    for (size_t i = 0; i < q.size(); ++i) q8->push_back(static_cast<uint8_t>(q[i] - lo[i & col]));
  } else if (fits16) {
    c->width = Width::I16;
    c->row = static_cast<uint32_t>(q16->size() + before);
    for (int64_t x : q) q16->push_back(static_cast<int16_t>(x));
  } else {
    c->width = Width::I32;
    c->row = static_cast<uint32_t>(q32->size() + before);
    for (int64_t x : q) q32->push_back(static_cast<int32_t>(x));
  }
}

const double* EvaluatorCore::SegmentData::jumpStart(uint32_t chain, uint32_t p) const {
  const uint64_t key = static_cast<uint64_t>(chain) << 32 | p;
  const auto it = std::lower_bound(jump_keys.begin(), jump_keys.end(), key);
  return it != jump_keys.end() && *it == key ? jump_rows.data() + 8 * static_cast<size_t>(it - jump_keys.begin()) : nullptr;
}

Status EvaluatorCore::addSegment(const Segment& segment) {
  if (added_ >= segment_count_) return corrupt("more segments than the header declares");
  const SegmentData* previous = added_ > 0 ? &segments_[added_ - 1] : nullptr;
  if (previous && segment.t0 != previous->t1) return corrupt("segments are not contiguous in time");
  PDEANIM_RETURN_IF_ERROR(resolveSegment(segment, previous, &segments_[added_]));
  ++added_;
  return Status();
}

Status EvaluatorCore::setSegment(uint32_t index, const Segment& segment, const Segment* previous) {
  PreparedSegment p;
  PDEANIM_RETURN_IF_ERROR(prepareSegment(index, segment, previous, &p));
  installSegment(&p);
  return Status();
}

Status EvaluatorCore::prepareSegment(uint32_t index, const Segment& segment, const Segment* previous,
                                     PreparedSegment* out) const {
  if (index >= segment_count_) return Status(ErrorCode::InvalidArgument, "segment index out of range");
  auto data = std::make_unique<SegmentData>();
  if (!previous && segmentContinues(segment)) {
    if (!canContinueLoaded(index)) return Status(ErrorCode::NotAvailable, "a continued segment needs the previous segment");
    PDEANIM_RETURN_IF_ERROR(resolveSegment(segment, &segments_[index - 1], data.get()));
  } else if (previous) {
    if (index == 0) return Status(ErrorCode::InvalidArgument, "segment 0 has no previous segment");
    // Only the previous segment's last pieces are read (their stored values and the last
    // knot interval), so resolve it without its own predecessor.
    SegmentData prev;
    Segment stripped = *previous;
    for (Term& t : stripped.terms)
      if (t.time == TimeKind::HermiteCont) t.time = TimeKind::HermiteStart;  // q = 0: start unused
      else if (t.time == TimeKind::ValueCont) t.time = TimeKind::ValueStart;  // only read if its chain has 2+ knots
    PDEANIM_RETURN_IF_ERROR(resolveSegment(stripped, nullptr, &prev));
    // A stripped ValueCont chain with one knot has an unknown last piece (its start value
    // is in segment index-2): a ValueCont after it stays Corrupt, as with init().
    if (!prev.grid && previous->term_offsets.size() == 3 * static_cast<size_t>(curve_count_) + 1)
      for (size_t ca = 0; ca < 3 * static_cast<size_t>(curve_count_); ++ca)
        for (uint32_t ch = prev.chainAt(ca); ch < prev.chainAt(ca + 1); ++ch) {
          ChainData& cd = prev.chains[ch];
          if (!(cd.flags & kValue) || prev.groups[cd.group].pieces != 1) continue;
          for (uint32_t i = previous->term_offsets[ca]; i < previous->term_offsets[ca + 1]; ++i)
            if (previous->terms[i].time == TimeKind::ValueCont && previous->terms[i].basis == cd.basis)
              cd.flags = static_cast<uint8_t>(cd.flags & ~kLastStored);
        }
    PDEANIM_RETURN_IF_ERROR(resolveSegment(segment, &prev, data.get()));
  } else {
    PDEANIM_RETURN_IF_ERROR(resolveSegment(segment, nullptr, data.get()));
  }
  out->index = index;
  out->data = std::move(data);
  return Status();
}

double EvaluatorCore::policyTime(double t) const {
  const double dur = t_end_ - t_start_;
  if (options_.policy == TimePolicy::Loop && dur > 0) {
    double x = std::fmod(t - t_start_, dur);
    if (x < 0) x += dur;
    t = t_start_ + x;
  }
  return std::min(std::max(t, t_start_), t_end_);
}

void EvaluatorCore::dropSegment(uint32_t index) {
  if (index < segment_count_) segments_[index] = SegmentData();
}

Status EvaluatorCore::windowSegment(uint32_t index, double t_lo, double t_hi) {
  if (index >= segment_count_ || !segments_[index].loaded)
    return Status(ErrorCode::InvalidArgument, "windowSegment: segment not loaded");
  if (!(t_lo <= t_hi)) return Status(ErrorCode::InvalidArgument, "windowSegment: bad time range");
  SegmentData& seg = segments_[index];
  if (seg.grid) return Status();
  if (seg.curves_windowed) return Status(ErrorCode::InvalidArgument, "windowSegment: the segment is windowed already");
  // tau is monotone in t (evaluate computes it the same way), so every t in [t_lo, t_hi]
  // has its tau in [tau_lo, tau_hi], and its piece between those of the two ends.
  const double tau_lo = std::min(1.0, std::max(0.0, segmentTau(seg, t_lo)));
  const double tau_hi = std::min(1.0, std::max(0.0, segmentTau(seg, t_hi)));
  unpackKnots(&seg);
  std::vector<float> knots;
  for (KnotGroup& g : seg.groups) {
    const float* all = seg.knots.data() + g.knot_begin;
    const uint32_t lo = findPiece(all, g.pieces, tau_lo), hi = findPiece(all, g.pieces, tau_hi);
    g.lo = static_cast<uint16_t>(lo);
    g.hi = static_cast<uint16_t>(hi);
    g.first = static_cast<uint16_t>(lo >= 2 ? lo - 2 : 0);
    const uint32_t from = std::max<uint32_t>(g.first, 1), to = std::min<uint32_t>(g.pieces, hi + 1);  // knots k_from .. k_to
    const uint32_t at = static_cast<uint32_t>(knots.size());
    knots.insert(knots.end(), all + (from - 1), all + to);
    g.knot_begin = at;
  }
  // Each chain's rows first - 1 (the row before, for a continued Value chain) .. min(K, hi + 1),
  // after a U8 chain's column bases.
  std::vector<uint8_t> q8;
  std::vector<int16_t> q16;
  std::vector<int32_t> q32;
  std::vector<double> qd;
  std::vector<int64_t> q;  // a chain's rows held, as integers
  for (ChainData& c : seg.chains) {
    const KnotGroup& g = seg.groups[c.group];
    const size_t n = rowSize(c);
    const size_t before = (c.flags & kValue) && (c.flags & kCont) ? n : 0;  // the row before row `first`
    const size_t last = std::min<uint32_t>(g.pieces, g.hi + 1u);
    const size_t begin = c.row + n * g.first - before, end = c.row + n * (last + 1);  // c.row: row 0 (not windowed)
    if (c.width == Width::F64) {
      c.row = static_cast<uint32_t>(qd.size() + before);
      qd.insert(qd.end(), seg.qd.begin() + static_cast<long>(begin), seg.qd.begin() + static_cast<long>(end));
      continue;
    }
    // The q of the rows held, then the narrowest exact form for them alone (a few rows:
    // int16 often beats a byte over per-column bases).
    q.clear();
    int32_t base[8] = {};
    const bool bytes = c.width == Width::U8 || c.width == Width::U8S;
    if (bytes) u8Bases(seg.q8, c, base);
    for (size_t i = begin; i < end; ++i)
      q.push_back(bytes ? int64_t(base[(i - begin) % n]) + seg.q8[i]
                  : c.width == Width::I16 ? int64_t(seg.q16[i])
                                          : int64_t(seg.q32[i]));
    storeRows(q, n, before, &c, &q8, &q16, &q32);
  }
  seg.knots = std::move(knots);
  if (options_.packed_knots) packKnots(&seg);
  seg.q8 = std::move(q8);
  seg.q16 = std::move(q16);
  seg.q32 = std::move(q32);
  seg.qd = std::move(qd);
  seg.curves_windowed = true;
  seg.tau_lo = tau_lo;
  seg.tau_hi = tau_hi;
  return Status();
}

bool EvaluatorCore::segmentHolds(uint32_t index, double t) const {
  if (index >= segment_count_ || !segments_[index].loaded) return false;
  const SegmentData& seg = segments_[index];
  if (seg.windowed) {  // a grid segment of setGridSegment: the frames t needs are held or reachable
    const double tg = gridTime(seg, t);
    if (gridFramesHeld(seg, tg)) return true;
    const uint32_t target = gridDecodeTarget(seg, tg);
    return target < seg.reader.framesHeld() && (seg.reader.nextFrame() <= target || seg.reader.canRewind());
  }
  return seg.holdsTau(segmentTau(seg, t));
}

int EvaluatorCore::segmentForTime(double t) const {
  if (!std::isfinite(t)) return -1;
  return segmentForPolicyTime(policyTime(t));
}

int EvaluatorCore::segmentForPolicyTime(double t) const {
  if (segment_count_ == 0 || !std::isfinite(t)) return -1;
  // Segment i holds [t0, t1); the last segment also holds its t1.
  for (uint32_t i = 0; i < segment_count_; ++i) {
    const SegmentData& s = segments_[i];
    if (!s.loaded) continue;
    const bool last = (i + 1 == segment_count_);
    if (t >= s.t0 && (t < s.t1 || (last && t <= s.t1) || (s.t1 == s.t0 && t == s.t0))) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace pdeanim
