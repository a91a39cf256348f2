// Page and coder study for format 3.0 (research/README.md "Page and coder study").
//
// Reads .pdeanim files with the format library (readEncoded) and recodes what they hold:
//   q     the 'SEGR' q values ("Q_Prediction" residuals and "Q_Context", spec §8.7
//         "Q_Stream") of every non-grid segment, with the coders
//           a   the format's (format/q_coding.cpp, called as is),
//           b   the same bits, a decoder with branchless updates, one 16-bit state per
//               bin, classes by clz and no bounds check (the encoder checks the bytes equal a's),
//           c1  adaptive multi-symbol rANS: the magnitude class (0..14, 15 escape) per
//               context, sign and mantissa raw in a side bit stream,
//           c2  as c1, sign and the two bits below the leading one adaptive,
//           d   static rANS: per-file class tables (12-bit, a lookup decode; the table's
//               zstd size counted), sign and mantissa raw;
//         T / L suffixes: initial state from a per-file table (counted) / from the other
//         files' table (leave-one-out: a table built into the decoder, 0 bytes);
//   page  the same split into pages of P frames, each its own stream (see makeStream for
//         the predictor modes keeppred / independent / keyed / rest);
//   motn  the 'MOTN' knot stream (spec §8.11) whole and in blocks of B knots;
//   fields (--fields only) the 'SEGR' term fields' bytes, whole segments and per page;
//   speed  (--speed only) decode times, every configuration timed in turn within each run.
// Every decoder is run and checked against the values it was given; decode times are the
// best of --reps runs (the machine is shared: the minimum is the least disturbed).
//
//   page_study [--time] [--speed] [--fields] [--reps N] [--pages 4,8,16,30] [--no-pages] [--no-motn]
//              FAMILY:SCENE:BOUND:FILE ...   > rows.tsv
//
// All files of one bound go in one call (the leave-one-out tables are over them).
// Output: one TSV row per file x study x variant x page length (README lists the columns).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <zstd.h>

#include "format/motion_coding.h"
#include "format/payloads.h"
#include "format/pdeanim_format.h"
#include "format/q_coding.h"
#include "format/range_coder.h"
#include "format/term_coding.h"
#include "format/validate.h"

using namespace pdeanim;

namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

inline int cls32(int32_t v) {  // magnitude class by clz: 0 for 0, else 1 + floor(log2 |v|)
  const uint32_t m = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
  return m == 0 ? 0 : 32 - __builtin_clz(m);
}

// --- One q stream: a segment or a page of it --------------------------------------------
struct QStream {
  std::vector<int32_t> res;      // 8 n, coefficient-major (as qResiduals)
  std::vector<QTermInfo> info;   // n
  std::vector<int8_t> dstep;     // step[nb] - step[k] (neighbour's class shift), 0 if none
  size_t values = 0;             // coded values (j < count)
  void finishInfo() {
    const size_t n = info.size();
    dstep.assign(n, 0);
    values = 0;
    for (size_t k = 0; k < n; ++k) {
      values += info[k].count;
      if (info[k].neighbour >= 0) dstep[k] = static_cast<int8_t>(info[static_cast<size_t>(info[k].neighbour)].step - info[k].step);
    }
  }
};

// "Q_Context" (spec §8.7) from the magnitude classes decoded so far (cls, same layout as res).
inline int qctx(const QStream& s, const uint8_t* cls, size_t n, int j, size_t k) {
  int qa = 7, qb = 7;
  if (j > 0) {
    const int a = cls[(j - 1) * n + k];
    qa = a > 6 ? 6 : a;
  }
  const int64_t nb = s.info[k].neighbour;
  if (nb >= 0) {
    const int c = cls[j * n + static_cast<size_t>(nb)];
    if (c == 0) {
      qb = 0;
    } else {
      int sh = c + s.dstep[k];
      sh = sh < 1 ? 1 : sh;
      qb = sh > 6 ? 6 : sh;
    }
  }
  return (j * 8 + qa) * 8 + qb;
}
constexpr int kCtx = 512;

// Calls f(j, k, ctx) for every coded value in coding order, with classes from `res`.
template <class F>
void forEachValue(const QStream& s, const std::vector<int32_t>& res, std::vector<uint8_t>* cls, F f) {
  const size_t n = s.info.size();
  cls->assign(8 * n, 0);
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k)
      if (j < s.info[k].count) {
        const int c = qctx(s, cls->data(), n, j, k);
        f(j, k, c);
        (*cls)[j * n + k] = static_cast<uint8_t>(cls32(res[j * n + k]));
      }
}

// --- (a) the format's coder -------------------------------------------------------------
size_t encodeA(const QStream& s, std::vector<uint8_t>* out) {
  out->clear();
  encodeQStream(s.res, s.info, out);
  return out->size();
}
bool decodeA(const QStream& s, const std::vector<uint8_t>& in, std::vector<int32_t>* res) {
  return decodeQStream(in.data(), in.size(), s.info, res).ok();
}

// --- (b) the same bits, micro-optimised decoder; also an encoder with trained initial state
// Prob as one uint16: p (12 bits, 1..4095) | min(n, 4) << 12: the shift is 1 + that.
struct FastCtx {
  uint16_t zero, sign, exp[31], mant[32][3];
};
constexpr uint16_t kInitProb = 2048;
void initFast(FastCtx* c, size_t count) {
  for (size_t i = 0; i < count; ++i) {
    uint16_t* p = reinterpret_cast<uint16_t*>(&c[i]);
    for (size_t k = 0; k < sizeof(FastCtx) / 2; ++k) p[k] = kInitProb;
  }
}

class FastDecoder {
 public:
  explicit FastDecoder(const uint8_t* p) : p_(p) {
    for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | *p_++;
  }
  inline int bit(uint16_t* st) {
    const uint32_t s = *st;
    const uint32_t p = s & 0xFFF, n = s >> 12;
    const uint32_t bound = (range_ >> 12) * p;
    const int b = code_ >= bound;
    const uint32_t shift = 1 + n;
    const uint32_t nn = n + (n < 4);
    // branchless: both candidate states, selected
    const uint32_t p0 = p + ((4096 - p) >> shift), p1 = p - (p >> shift);
    const uint32_t r0 = bound, r1 = range_ - bound;
    code_ -= b ? bound : 0;
    range_ = b ? r1 : r0;
    *st = static_cast<uint16_t>((b ? p1 : p0) | (nn << 12));
    if (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | *p_++;
      if (range_ < (1u << 24)) {
        range_ <<= 8;
        code_ = (code_ << 8) | *p_++;
      }
    }
    return b;
  }
  inline uint32_t direct(int count) {
    uint32_t v = 0;
    for (int i = 0; i < count; ++i) {
      range_ >>= 1;
      const uint32_t b = code_ >= range_;
      code_ -= b ? range_ : 0;
      v = (v << 1) | b;
      if (range_ < (1u << 24)) {
        range_ <<= 8;
        code_ = (code_ << 8) | *p_++;
      }
    }
    return v;
  }
  inline int32_t decodeInt(FastCtx* c) {
    if (!bit(&c->zero)) return 0;
    int e = 0;
    while (e < 31 && bit(&c->exp[e])) ++e;
    const int neg = bit(&c->sign);
    uint32_t m = 1;
    if (e >= 1) {
      const int b1 = bit(&c->mant[e][0]);
      m = (m << 1) | static_cast<uint32_t>(b1);
      if (e >= 2) {
        m = (m << 1) | static_cast<uint32_t>(bit(&c->mant[e][1 + b1]));
        if (e > 2) m = (m << (e - 2)) | direct(e - 2);
      }
    }
    return static_cast<int32_t>(neg ? 0u - m : m);
  }

 private:
  const uint8_t* p_;
  uint32_t range_ = 0xFFFFFFFFu, code_ = 0;
};

// The encoder side of (b) with a chosen initial state (the format's encoder needs p = 2048,
// n = 0 everywhere; a trained table gives other initial states).
class FastEncoder {
 public:
  void bit(uint16_t* st, int bit) {
    const uint32_t s = *st, p = s & 0xFFF, n = s >> 12;
    const uint32_t bound = (range_ >> 12) * p;
    if (bit == 0) {
      range_ = bound;
      *st = static_cast<uint16_t>((p + ((4096 - p) >> (1 + n))) | ((n + (n < 4)) << 12));
    } else {
      low_ += bound;
      range_ -= bound;
      *st = static_cast<uint16_t>((p - (p >> (1 + n))) | ((n + (n < 4)) << 12));
    }
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      shiftLow();
    }
  }
  void direct(uint32_t value, int count) {
    for (int i = count - 1; i >= 0; --i) {
      range_ >>= 1;
      if ((value >> i) & 1u) low_ += range_;
      while (range_ < (1u << 24)) {
        range_ <<= 8;
        shiftLow();
      }
    }
  }
  void encodeInt(FastCtx* c, int32_t v) {
    bit(&c->zero, v != 0);
    if (v == 0) return;
    const uint32_t m = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
    const int e = 31 - __builtin_clz(m);
    for (int i = 0; i < e; ++i) bit(&c->exp[i], 1);
    if (e < 31) bit(&c->exp[e], 0);
    bit(&c->sign, v < 0);
    if (e >= 1) {
      const int b1 = (m >> (e - 1)) & 1;
      bit(&c->mant[e][0], b1);
      if (e >= 2) {
        bit(&c->mant[e][1 + b1], (m >> (e - 2)) & 1);
        direct(m, e - 2);
      }
    }
  }
  void finish(std::vector<uint8_t>* out) {
    for (int i = 0; i < 5; ++i) shiftLow();
    *out = bytes_;
  }

 private:
  void shiftLow() {
    if (static_cast<uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = static_cast<uint8_t>(low_ >> 32);
      uint8_t b = cache_;
      do {
        if (first_)
          first_ = false;
        else
          bytes_.push_back(static_cast<uint8_t>(b + carry));
        b = 0xFF;
      } while (--pending_ != 0);
      cache_ = static_cast<uint8_t>(low_ >> 24);
    }
    ++pending_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t pending_ = 1;
  bool first_ = true;
  std::vector<uint8_t> bytes_;
};

// A trained initial state for (b): per context and bin, p from the file's counts.
using FastTable = std::vector<FastCtx>;

size_t encodeB(const QStream& s, const FastTable* init, std::vector<uint8_t>* out) {
  std::vector<FastCtx> ctx(kCtx);
  if (init) ctx = *init; else initFast(ctx.data(), kCtx);
  FastEncoder rc;
  std::vector<uint8_t> cls;
  forEachValue(s, s.res, &cls, [&](int j, size_t k, int c) { rc.encodeInt(&ctx[c], s.res[j * s.info.size() + k]); });
  rc.finish(out);
  return out->size();
}

struct Scratch {
  std::vector<uint8_t> cls;
  std::vector<FastCtx> fctx;
  std::vector<uint8_t> padded;
};

bool decodeB(const QStream& s, const std::vector<uint8_t>& in, const FastTable* init, Scratch* sc,
             std::vector<int32_t>* res) {
  const size_t n = s.info.size();
  // No bounds check in the hot loop: the stream is read from a copy padded with zeros
  // (a reader that owns the file's bytes would pad the page buffer once).
  sc->padded.assign(in.size() + 64, 0);
  std::memcpy(sc->padded.data(), in.data(), in.size());
  sc->fctx.resize(kCtx);
  if (init) std::memcpy(sc->fctx.data(), init->data(), sizeof(FastCtx) * kCtx);
  else initFast(sc->fctx.data(), kCtx);
  res->assign(8 * n, 0);
  sc->cls.assign(8 * n, 0);
  FastDecoder rc(sc->padded.data());
  uint8_t* cls = sc->cls.data();
  int32_t* r = res->data();
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k)
      if (j < s.info[k].count) {
        const int32_t v = rc.decodeInt(&sc->fctx[qctx(s, cls, n, j, k)]);
        r[j * n + k] = v;
        cls[j * n + k] = static_cast<uint8_t>(cls32(v));
      }
  return true;
}

// --- rANS (c, d): 32-bit state, 16-bit words, 15-bit probabilities --------------------------
constexpr int kSymbols = 16;         // magnitude class 0..14; 15 = escape (class - 15 in 5 raw bits)
constexpr uint32_t kProb = 15, kTot = 1u << kProb;
constexpr uint32_t kL = 1u << 16;

struct BitWriter {
  std::vector<uint8_t> bytes;
  uint64_t acc = 0;
  int nb = 0;
  void put(uint32_t v, int n) {  // n <= 32, LSB first
    if (n == 0) return;
    acc |= static_cast<uint64_t>(v & (n == 32 ? 0xFFFFFFFFu : ((1u << n) - 1))) << nb;
    nb += n;
    while (nb >= 8) {
      bytes.push_back(static_cast<uint8_t>(acc));
      acc >>= 8;
      nb -= 8;
    }
  }
  void flush() {
    if (nb > 0) bytes.push_back(static_cast<uint8_t>(acc));
    acc = 0;
    nb = 0;
  }
};
struct BitReader {
  const uint8_t* p;
  uint64_t pos = 0;  // bits
  inline uint32_t get(int n) {  // n <= 25; p padded by >= 8 bytes
    uint64_t w;
    std::memcpy(&w, p + (pos >> 3), 8);
    const uint32_t v = static_cast<uint32_t>((w >> (pos & 7)) & ((1ull << n) - 1));
    pos += n;
    return v;
  }
  inline uint32_t getLong(int n) {  // n <= 32
    if (n <= 25) return get(n);
    const uint32_t lo = get(16);
    return lo | (get(n - 16) << 16);
  }
};

// An adaptive CDF (AV1-like): c[i] = P(symbol < i) over K = kTot - 16, coded as c[i] + i so
// that every symbol keeps a frequency >= 1.
constexpr uint32_t kCdfK = kTot - kSymbols;
struct Cdf {
  uint16_t c[kSymbols + 1];
  uint16_t count;
};
void initCdf(Cdf* d) {
  for (int i = 0; i <= kSymbols; ++i) d->c[i] = static_cast<uint16_t>(kCdfK * i / kSymbols);
  d->count = 0;
}
inline void adaptCdf(Cdf* d, int sym) {
  const int rate = 3 + (d->count > 15) + (d->count > 31) + (d->count > 63);  // fast first, then slower
  if (d->count < 255) ++d->count;
  for (int i = 1; i < kSymbols; ++i) {
    if (i <= sym)
      d->c[i] = static_cast<uint16_t>(d->c[i] - (d->c[i] >> rate));
    else
      d->c[i] = static_cast<uint16_t>(d->c[i] + ((kCdfK - d->c[i]) >> rate));
  }
}
inline uint32_t cdfStart(const Cdf& d, int s) { return d.c[s] + static_cast<uint32_t>(s); }

// Adaptive binary in rANS: p = P(0) in 1..kTot-1.
struct Bin {
  uint16_t p = kTot / 2;
  uint8_t n = 0;
};
inline void adaptBin(Bin* b, int bit) {
  const int sh = 1 + (b->n < 4 ? b->n : 4);
  if (b->n < 255) ++b->n;
  if (bit == 0)
    b->p = static_cast<uint16_t>(b->p + ((kTot - b->p) >> sh));
  else
    b->p = static_cast<uint16_t>(b->p - (b->p >> sh));
  if (b->p < 16) b->p = 16;
  if (b->p > kTot - 16) b->p = static_cast<uint16_t>(kTot - 16);
}

// The model of variant c: per context a class CDF; c2 also sign per context and the two
// mantissa bits below the leading one per (context, exponent < 16) adaptive.
struct CModel {
  Cdf cls;
  Bin sign;
  Bin mant[16][3];
};

struct RansSym {
  uint32_t start, freq;
};

// Encodes the symbol list (in decode order) backwards. Stream: 4-byte state, then words.
void ransEncode(const std::vector<RansSym>& syms, std::vector<uint8_t>* out) {
  uint32_t x = kL;
  std::vector<uint16_t> words;
  for (size_t i = syms.size(); i-- > 0;) {
    const RansSym& s = syms[i];
    const uint64_t xmax = (uint64_t{kL >> kProb} << 16) * s.freq;
    if (x >= xmax) {
      words.push_back(static_cast<uint16_t>(x));
      x >>= 16;
    }
    x = ((x / s.freq) << kProb) + (x % s.freq) + s.start;
  }
  out->clear();
  for (int b = 0; b < 4; ++b) out->push_back(static_cast<uint8_t>(x >> (8 * b)));
  for (size_t i = words.size(); i-- > 0;) {
    out->push_back(static_cast<uint8_t>(words[i]));
    out->push_back(static_cast<uint8_t>(words[i] >> 8));
  }
}

struct RansDecoder {
  uint32_t x;
  const uint8_t* p;
  explicit RansDecoder(const uint8_t* in) : p(in + 4) { std::memcpy(&x, in, 4); }
  inline uint32_t slot() const { return x & (kTot - 1); }
  inline void advance(uint32_t start, uint32_t freq) {
    x = freq * (x >> kProb) + (x & (kTot - 1)) - start;
    if (x < kL) {
      uint16_t w;
      std::memcpy(&w, p, 2);
      p += 2;
      x = (x << 16) | w;
    }
  }
  inline int bin(Bin* b) {
    const int bit = slot() >= b->p;
    if (bit) advance(b->p, kTot - b->p); else advance(0, b->p);
    adaptBin(b, bit);
    return bit;
  }
};
inline RansSym binSym(const Bin& b, int bit) { return bit ? RansSym{b.p, kTot - b.p} : RansSym{0, b.p}; }

// A coded page/segment of c or d: [varint rANS bytes][rANS][raw bits].
void putVarint(std::vector<uint8_t>* out, uint64_t v) {
  while (v >= 0x80) {
    out->push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<uint8_t>(v));
}
const uint8_t* getVarint(const uint8_t* p, uint64_t* v) {
  *v = 0;
  for (int s = 0;; s += 7) {
    *v |= static_cast<uint64_t>(*p & 0x7F) << s;
    if (!(*p++ & 0x80)) return p;
  }
}

struct CCoderOpts {
  bool model_sign_mant = false;  // c2
  const std::vector<CModel>* init = nullptr;  // trained initial state (pages)
};

size_t encodeC(const QStream& s, const CCoderOpts& o, std::vector<uint8_t>* out) {
  std::vector<CModel> m(kCtx);
  if (o.init) m = *o.init; else for (CModel& x : m) initCdf(&x.cls);
  std::vector<RansSym> syms;
  BitWriter raw;
  std::vector<uint8_t> cls;
  const size_t n = s.info.size();
  forEachValue(s, s.res, &cls, [&](int j, size_t k, int c) {
    const int32_t v = s.res[j * n + k];
    CModel& cm = m[c];
    const int cl = cls32(v);
    const int sym = cl < kSymbols - 1 ? cl : kSymbols - 1;
    syms.push_back({cdfStart(cm.cls, sym), cdfStart(cm.cls, sym + 1) - cdfStart(cm.cls, sym)});
    adaptCdf(&cm.cls, sym);
    if (sym == kSymbols - 1) raw.put(static_cast<uint32_t>(cl - (kSymbols - 1)), 5);
    if (cl == 0) return;
    const uint32_t mag = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
    const int e = cl - 1;
    if (o.model_sign_mant) {
      syms.push_back(binSym(cm.sign, v < 0));
      adaptBin(&cm.sign, v < 0);
      int rest = e;
      if (e >= 1 && e < 16) {
        const int b1 = (mag >> (e - 1)) & 1;
        syms.push_back(binSym(cm.mant[e][0], b1));
        adaptBin(&cm.mant[e][0], b1);
        rest = e - 1;
        if (e >= 2) {
          const int b2 = (mag >> (e - 2)) & 1;
          syms.push_back(binSym(cm.mant[e][1 + b1], b2));
          adaptBin(&cm.mant[e][1 + b1], b2);
          rest = e - 2;
        }
      }
      raw.put(mag, rest);
    } else {
      raw.put(v < 0, 1);
      raw.put(mag, e);
    }
  });
  raw.flush();
  std::vector<uint8_t> r;
  ransEncode(syms, &r);
  out->clear();
  putVarint(out, r.size());
  out->insert(out->end(), r.begin(), r.end());
  out->insert(out->end(), raw.bytes.begin(), raw.bytes.end());
  return out->size();
}

struct CScratch {
  std::vector<uint8_t> cls, padded;
  std::vector<CModel> m;
};

bool decodeC(const QStream& s, const std::vector<uint8_t>& in, const CCoderOpts& o, CScratch* sc,
             std::vector<int32_t>* res) {
  const size_t n = s.info.size();
  sc->padded.assign(in.size() + 64, 0);
  std::memcpy(sc->padded.data(), in.data(), in.size());
  uint64_t rbytes = 0;
  const uint8_t* p = getVarint(sc->padded.data(), &rbytes);
  RansDecoder rd(p);
  BitReader br{p + rbytes};
  if (o.init) sc->m = *o.init; else { sc->m.resize(kCtx); for (CModel& x : sc->m) { x = CModel(); initCdf(&x.cls); } }
  res->assign(8 * n, 0);
  sc->cls.assign(8 * n, 0);
  uint8_t* cls = sc->cls.data();
  int32_t* r = res->data();
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= s.info[k].count) continue;
      CModel& cm = sc->m[qctx(s, cls, n, j, k)];
      const uint32_t sl = rd.slot();
      int sym = 0;  // count of starts <= slot, branchless
      for (int i = 1; i < kSymbols; ++i) sym += cdfStart(cm.cls, i) <= sl;
      const uint32_t st = cdfStart(cm.cls, sym);
      rd.advance(st, cdfStart(cm.cls, sym + 1) - st);
      adaptCdf(&cm.cls, sym);
      int cl = sym;
      if (sym == kSymbols - 1) cl += static_cast<int>(br.get(5));
      int32_t v = 0;
      if (cl != 0) {
        const int e = cl - 1;
        uint32_t mag = 1;
        int neg;
        if (o.model_sign_mant) {
          neg = rd.bin(&cm.sign);
          int rest = e;
          if (e >= 1 && e < 16) {
            const int b1 = rd.bin(&cm.mant[e][0]);
            mag = (mag << 1) | b1;
            rest = e - 1;
            if (e >= 2) {
              mag = (mag << 1) | static_cast<uint32_t>(rd.bin(&cm.mant[e][1 + b1]));
              rest = e - 2;
            }
          }
          mag = rest > 0 ? (mag << rest) | br.getLong(rest) : mag;
        } else {
          neg = static_cast<int>(br.get(1));
          mag = e > 0 ? (1u << e) | br.getLong(e) : 1u;
        }
        v = static_cast<int32_t>(neg ? 0u - mag : mag);
      }
      r[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(cl);
    }
  return true;
}

// --- (d) static tables: per-file class frequencies per context (12-bit, lookup decode) --------
constexpr uint32_t kSProb = 12, kSTot = 1u << kSProb;
struct StaticTable {
  std::vector<std::array<uint16_t, kSymbols + 1>> start;  // per context cumulative (kSTot at the end)
  std::vector<std::vector<uint8_t>> lut;                    // per context slot -> symbol
  std::vector<bool> used;                                   // seen in the training
  size_t bytes = 0;                                         // its stored size (zstd of varints)
};

// Normalises counts to kSTot with every symbol >= 1.
std::array<uint16_t, kSymbols + 1> normalise(const std::array<uint64_t, kSymbols>& cnt) {
  std::array<uint16_t, kSymbols + 1> st{};
  uint64_t tot = 0;
  for (uint64_t c : cnt) tot += c;
  std::array<uint32_t, kSymbols> f{};
  if (tot == 0) {
    for (int i = 0; i < kSymbols; ++i) f[i] = kSTot / kSymbols;
  } else {
    uint32_t sum = 0;
    int big = 0;
    for (int i = 0; i < kSymbols; ++i) {
      // every symbol >= 1: a page's contexts and classes need not all occur in the training
      f[i] = std::max<uint32_t>(1, static_cast<uint32_t>(cnt[i] * kSTot / tot));
      sum += f[i];
      if (f[i] > f[big]) big = i;
    }
    // fix the sum on the largest (it stays >= 1: the largest holds >= 1/16 of the total)
    f[big] = static_cast<uint32_t>(static_cast<int64_t>(f[big]) + static_cast<int64_t>(kSTot) - sum);
  }
  for (int i = 0; i < kSymbols; ++i) st[i + 1] = static_cast<uint16_t>(st[i] + f[i]);
  return st;
}

size_t zstdSize(const std::vector<uint8_t>& v) {
  std::vector<uint8_t> out(ZSTD_compressBound(v.size()));
  return ZSTD_compress(out.data(), out.size(), v.data(), v.size(), 19);
}

using Counts = std::vector<std::array<uint64_t, kSymbols>>;  // per context, class symbol counts
Counts countStatic(const std::vector<QStream>& streams) {
  Counts cnt(kCtx);
  for (auto& a : cnt) a.fill(0);
  std::vector<uint8_t> cls;
  for (const QStream& s : streams)
    forEachValue(s, s.res, &cls, [&](int j, size_t k, int c) {
      const int cl = cls32(s.res[j * s.info.size() + k]);
      ++cnt[c][cl < kSymbols - 1 ? cl : kSymbols - 1];
    });
  return cnt;
}
StaticTable tableFromCounts(const Counts& cnt) {
  StaticTable t;
  t.start.resize(kCtx);
  t.lut.resize(kCtx);
  t.used.assign(kCtx, false);
  std::vector<uint8_t> ser;  // per context: used flag, then the 16 frequencies as varints
  for (int c = 0; c < kCtx; ++c) {
    uint64_t tot = 0;
    for (uint64_t x : cnt[c]) tot += x;
    ser.push_back(tot != 0);
    t.used[c] = tot != 0;
    t.start[c] = normalise(cnt[c]);  // an unused context: uniform, not stored
    t.lut[c].resize(kSTot);
    if (tot == 0) {
      for (uint32_t sl = 0; sl < kSTot; ++sl) t.lut[c][sl] = static_cast<uint8_t>(sl / (kSTot / kSymbols));
      continue;
    }
    for (int i = 0; i < kSymbols; ++i) putVarint(&ser, t.start[c][i + 1] - t.start[c][i]);
    for (int i = 0; i < kSymbols; ++i)
      for (uint32_t sl = t.start[c][i]; sl < t.start[c][i + 1]; ++sl) t.lut[c][sl] = static_cast<uint8_t>(i);
  }
  t.bytes = zstdSize(ser);
  return t;
}
StaticTable trainStatic(const std::vector<QStream>& streams) { return tableFromCounts(countStatic(streams)); }

constexpr uint32_t kSL = 1u << 16;
size_t encodeD(const QStream& s, const StaticTable& t, std::vector<uint8_t>* out) {
  std::vector<RansSym> syms;
  BitWriter raw;
  std::vector<uint8_t> cls;
  const size_t n = s.info.size();
  forEachValue(s, s.res, &cls, [&](int j, size_t k, int c) {
    const int32_t v = s.res[j * n + k];
    const int cl = cls32(v);
    const int sym = cl < kSymbols - 1 ? cl : kSymbols - 1;
    syms.push_back({t.start[c][sym], static_cast<uint32_t>(t.start[c][sym + 1] - t.start[c][sym])});
    if (sym == kSymbols - 1) raw.put(static_cast<uint32_t>(cl - (kSymbols - 1)), 5);
    if (cl == 0) return;
    const uint32_t mag = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
    raw.put(v < 0, 1);
    raw.put(mag, cl - 1);
  });
  raw.flush();
  // rANS with 12-bit probabilities
  uint32_t x = kSL;
  std::vector<uint16_t> words;
  for (size_t i = syms.size(); i-- > 0;) {
    const RansSym& sy = syms[i];
    const uint64_t xmax = (uint64_t{kSL >> kSProb} << 16) * sy.freq;  // 2^32 for a certain symbol
    if (x >= xmax) {
      words.push_back(static_cast<uint16_t>(x));
      x >>= 16;
    }
    x = ((x / sy.freq) << kSProb) + (x % sy.freq) + sy.start;
  }
  std::vector<uint8_t> r;
  for (int b = 0; b < 4; ++b) r.push_back(static_cast<uint8_t>(x >> (8 * b)));
  for (size_t i = words.size(); i-- > 0;) {
    r.push_back(static_cast<uint8_t>(words[i]));
    r.push_back(static_cast<uint8_t>(words[i] >> 8));
  }
  out->clear();
  putVarint(out, r.size());
  out->insert(out->end(), r.begin(), r.end());
  out->insert(out->end(), raw.bytes.begin(), raw.bytes.end());
  return out->size();
}

bool decodeD(const QStream& s, const std::vector<uint8_t>& in, const StaticTable& t, CScratch* sc,
             std::vector<int32_t>* res) {
  const size_t n = s.info.size();
  sc->padded.assign(in.size() + 64, 0);
  std::memcpy(sc->padded.data(), in.data(), in.size());
  uint64_t rbytes = 0;
  const uint8_t* p = getVarint(sc->padded.data(), &rbytes);
  uint32_t x;
  std::memcpy(&x, p, 4);
  const uint8_t* wp = p + 4;
  BitReader br{p + rbytes};
  res->assign(8 * n, 0);
  sc->cls.assign(8 * n, 0);
  uint8_t* cls = sc->cls.data();
  int32_t* r = res->data();
  for (int j = 0; j < 8; ++j)
    for (size_t k = 0; k < n; ++k) {
      if (j >= s.info[k].count) continue;
      const int c = qctx(s, cls, n, j, k);
      const uint32_t sl = x & (kSTot - 1);
      const int sym = t.lut[c][sl];
      const uint32_t st = t.start[c][sym];
      x = (t.start[c][sym + 1] - st) * (x >> kSProb) + sl - st;
      if (x < kSL) {
        uint16_t w;
        std::memcpy(&w, wp, 2);
        wp += 2;
        x = (x << 16) | w;
      }
      int cl = sym;
      if (sym == kSymbols - 1) cl += static_cast<int>(br.get(5));
      int32_t v = 0;
      if (cl != 0) {
        const int neg = static_cast<int>(br.get(1));
        const int e = cl - 1;
        const uint32_t mag = e > 0 ? (1u << e) | br.getLong(e) : 1u;
        v = static_cast<int32_t>(neg ? 0u - mag : mag);
      }
      r[j * n + k] = v;
      cls[j * n + k] = static_cast<uint8_t>(cl);
    }
  return true;
}

// --- Trained initial states for pages (question 2) -------------------------------------
// (b): every binary bin's P(0) from the file's counts (12 bits, n = 4: slow adaptation from
// the start); stored as per used bin its 12-bit p (zstd of the byte stream: cost counted).
FastTable trainFast(const std::vector<QStream>& streams, size_t* bytes) {
  struct Cnt { uint64_t z = 0, o = 0; };
  std::vector<std::array<Cnt, sizeof(FastCtx) / 2>> cnt(kCtx);
  std::vector<uint8_t> cls;
  for (const QStream& s : streams)
    forEachValue(s, s.res, &cls, [&](int j, size_t k, int c) {
      const int32_t v = s.res[j * s.info.size() + k];
      auto& a = cnt[c];
      // bin indices as in FastCtx: 0 zero, 1 sign, 2..32 exp, 33.. mant[e][i] = 33 + 3e + i
      auto add = [&](int bin, int bit) { if (bit) ++a[bin].o; else ++a[bin].z; };
      add(0, v != 0);
      if (v == 0) return;
      const uint32_t m = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
      const int e = 31 - __builtin_clz(m);
      for (int i = 0; i < e; ++i) add(2 + i, 1);
      if (e < 31) add(2 + e, 0);
      add(1, v < 0);
      if (e >= 1) {
        const int b1 = (m >> (e - 1)) & 1;
        add(33 + 3 * e, b1);
        if (e >= 2) add(33 + 3 * e + 1 + b1, (m >> (e - 2)) & 1);
      }
    });
  FastTable t(kCtx);
  initFast(t.data(), kCtx);
  std::vector<uint8_t> ser;
  for (int c = 0; c < kCtx; ++c) {
    uint16_t* p = reinterpret_cast<uint16_t*>(&t[c]);
    for (size_t b = 0; b < sizeof(FastCtx) / 2; ++b) {
      const Cnt& x = cnt[c][b];
      if (x.z + x.o == 0) {
        ser.push_back(0);
        continue;
      }
      // quantised to 8 bits (what a table would store), then 12-bit p
      int q8 = static_cast<int>(std::lround(255.0 * (x.z + 0.5) / (x.z + x.o + 1.0)));
      q8 = std::clamp(q8, 1, 255);
      ser.push_back(static_cast<uint8_t>(q8));
      const uint32_t p12 = std::clamp<uint32_t>(static_cast<uint32_t>(q8) << 4, 16, 4080);
      p[b] = static_cast<uint16_t>(p12 | (4u << 12));
    }
  }
  *bytes = zstdSize(ser);
  return t;
}

// (c): every context's CDF from the static table's frequencies (rescaled to kCdfK), count
// 16 (the middle rate); sign and mantissa bins as for (b).
std::vector<CModel> trainC(const StaticTable& st) {
  std::vector<CModel> m(kCtx);
  for (int c = 0; c < kCtx; ++c) {
    initCdf(&m[c].cls);
    if (!st.used[c]) continue;
    for (int i = 0; i <= kSymbols; ++i)
      m[c].cls.c[i] = static_cast<uint16_t>(static_cast<uint64_t>(st.start[c][i]) * kCdfK / kSTot);
    m[c].cls.count = 16;
  }
  return m;
}

// --- Segments into streams and pages ----------------------------------------------------
// The frame offset (0..n) each term belongs to: knot kinds their knot's frame, a
// HermiteJump its previous knot's, every other term the segment start.
std::vector<int64_t> termFrames(const Segment& s) {
  const uint32_t n = s.frame_end - s.frame_begin;
  std::vector<int64_t> f(s.terms.size(), 0);
  for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot) {
    int64_t last = 0;
    for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i) {
      const Term& t = s.terms[i];
      if (t.time == TimeKind::HermiteEnd || t.time == TimeKind::ValueKnot) {
        last = std::llround(static_cast<double>(t.m) * n);
        f[i] = last;
      } else if (t.time == TimeKind::HermiteJump) {
        f[i] = last;
      } else {
        last = 0;
        f[i] = 0;
      }
    }
  }
  return f;
}

// The q stream of the terms of s with page[i] == want (or all if want < 0). "Q_Prediction"
// from a term of another page: mode 0 keeps it (only the contexts restart: not decodable
// alone, the split of the cost), mode 1 drops it (the value is coded whole: the page
// decodes alone), mode 2 predicts from the chain's start term instead when that is in
// page 0 (a page then needs page 0, the "key page", and itself). The neighbour is the
// previous coded term of the same curve and axis within the stream.
// The file's frame-0 values of each chain (mode 3): per (slot, basis) the first
// HermiteStart / ValueStart term of segment 0, held where a decoder keeps the static part.
struct RestRef {
  std::map<std::pair<size_t, int>, Term> start;  // (slot, basis) -> term
  const Segment* seg0 = nullptr;
};
RestRef restRef(const Encoded& e) {
  RestRef r;
  for (const Segment& s : e.segments) {
    if (s.grid) continue;
    r.seg0 = &s;
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot)
      for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i) {
        const Term& t = s.terms[i];
        if (t.time == TimeKind::HermiteStart || t.time == TimeKind::ValueStart) r.start.emplace(std::make_pair(slot, int(t.basis)), t);
      }
    break;
  }
  return r;
}
inline uint32_t predictQ(int32_t q, int s_prev, int s) {  // as format/chunk_segm.cpp ("Q_Prediction")
  const int d = s_prev - s;
  if (d >= 0) return d >= 32 ? 0u : static_cast<uint32_t>(q) << d;
  const int r = -d >= 31 ? 31 : -d;
  return static_cast<uint32_t>(q >> r);
}

// mode 3: as mode 1, and every Hermite / Value term left without a predictor (a page's
// first knot of a chain, a chain's first knot after a Cont start, a Start) is predicted
// from the file's frame-0 value of its chain (RestRef), except those references themselves.
// mode 4: as mode 3, but in a segment after the first, the terms outside its last page
// are predicted from the chain's last coded knot in the previous segment (`prev`, which
// lies in that segment's last page; fallback: frame 0), and the last page from frame 0:
// a page then needs itself, the static part and the previous segment's last page, which
// decodes alone (a Cont chain's evaluation needs that page anyway).
using KnotMap = std::map<std::pair<size_t, int>, Term>;
QStream makeStream(const Segment& s, const std::vector<int>& page, int want, int mode, const RestRef* rest = nullptr,
                   const KnotMap* prev = nullptr) {
  std::vector<int64_t> pred = hermitePredictors(s);
  if (want >= 0 && mode != 0)
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot)
      for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i) {
        if (pred[i] < 0 || page[static_cast<size_t>(pred[i])] == page[i]) continue;
        int64_t start = -1;
        if (mode == 2 && page[i] != 0)
          for (int64_t b = static_cast<int64_t>(i) - 1; b >= static_cast<int64_t>(s.term_offsets[slot]); --b) {
            const Term& t = s.terms[static_cast<size_t>(b)];
            if (t.basis != s.terms[i].basis) continue;
            if (t.time == TimeKind::HermiteStart || t.time == TimeKind::ValueStart) {
              if (page[static_cast<size_t>(b)] == 0 && timeKindIsValue(t.time) == timeKindIsValue(s.terms[i].time))
                start = b;
              break;
            }
            if (timeKindIsCont(t.time)) break;
          }
        pred[i] = start;
      }
  // Residuals computed on the full segment (predictors may sit in other pages when not
  // restarting), then taken for the page's terms.
  std::vector<int32_t> full = qResiduals(s, pred);
  int last_page = 0;
  for (int p : page) last_page = std::max(last_page, p);
  if ((mode == 3 || mode == 4) && rest) {
    size_t nc = 0;
    for (const Term& t : s.terms) nc += timeKindHasCoefficients(t.time);
    size_t k = 0;
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot)
      for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i) {
        const Term& t = s.terms[i];
        if (!timeKindHasCoefficients(t.time)) continue;
        const size_t kk = k++;
        if (pred[i] >= 0 || t.time < TimeKind::HermiteStart) continue;
        if (&s == rest->seg0 && (t.time == TimeKind::HermiteStart || t.time == TimeKind::ValueStart)) continue;
        const auto key = std::make_pair(slot, int(t.basis));
        const Term* r = nullptr;
        if (mode == 4 && prev && !page.empty() && page[i] != last_page) {
          const auto pt = prev->find(key);
          if (pt != prev->end() && timeKindIsValue(pt->second.time) == timeKindIsValue(t.time)) r = &pt->second;
        }
        if (!r) {
          const auto it = rest->start.find(key);
          if (it == rest->start.end() || timeKindIsValue(it->second.time) != timeKindIsValue(t.time)) continue;
          r = &it->second;
        }
        for (int j = 0; j < timeKindCoefficientCount(t.time); ++j)
          full[j * nc + kk] = static_cast<int32_t>(static_cast<uint32_t>(full[j * nc + kk]) - predictQ(r->q[j], r->step_exp, t.step_exp));
      }
  }
  std::vector<QTermInfo> finfo = qTermInfo(s, pred);
  size_t nfull = finfo.size();
  std::vector<int64_t> coded_index(s.terms.size(), -1);  // term -> index among coded terms
  {
    size_t k = 0;
    for (size_t i = 0; i < s.terms.size(); ++i)
      if (timeKindHasCoefficients(s.terms[i].time)) coded_index[i] = static_cast<int64_t>(k++);
  }
  // qTermInfo walks slots in order and terms in order, as term order: coded_index matches.
  QStream q;
  std::vector<size_t> sel;  // coded indices kept
  for (size_t i = 0; i < s.terms.size(); ++i)
    if (coded_index[i] >= 0 && (want < 0 || page[i] == want)) sel.push_back(static_cast<size_t>(coded_index[i]));
  const size_t n = sel.size();
  q.res.assign(8 * n, 0);
  q.info.resize(n);
  std::vector<int64_t> newidx(nfull, -1);
  for (size_t k = 0; k < n; ++k) newidx[sel[k]] = static_cast<int64_t>(k);
  for (size_t k = 0; k < n; ++k) {
    for (int j = 0; j < 8; ++j) q.res[j * n + k] = full[j * nfull + sel[k]];
    q.info[k] = finfo[sel[k]];
    // neighbour: the nearest earlier coded term of the same slot that is in this stream
    int64_t nb = finfo[sel[k]].neighbour;
    while (nb >= 0 && newidx[static_cast<size_t>(nb)] < 0) nb = finfo[static_cast<size_t>(nb)].neighbour;
    q.info[k].neighbour = nb >= 0 ? newidx[static_cast<size_t>(nb)] : -1;
  }
  q.finishInfo();
  return q;
}

struct FileData {
  std::string family, scene, bound, path;
  uint64_t file_bytes = 0;
  Encoded e;
};

// --- MOTN in blocks (question 3) --------------------------------------------------------
// A copy of format/motion_coding.cpp's coder (spec §8.11) over knots [k0, k1) of every
// channel, with the predictor restarting at k0 (knots before it unknown) and fresh contexts.
// rest: the block's first knot is predicted from the channel's knot 0 (held with the
// static part) instead of coded whole.
inline int64_t predictKnot(const int32_t* q, uint32_t k, uint32_t k0, int order, bool rest = false) {
  if (order == 0) return 0;
  if (k == k0) return rest && k0 > 0 ? q[0] : 0;
  const int64_t a = q[3 * (k - 1)];
  if (order == 1 || k == k0 + 1) return a;
  const int64_t b = q[3 * (k - 2)];
  if (order == 2) return 2 * a - b;
  return a + ((a - b) >> 1);
}
constexpr int kMClassNone = 9;
inline int mcap(int32_t v) {
  const int c = magnitudeClass(v);
  return c > 8 ? 8 : c;
}
inline int motionCtx(int c, int order, int a, int b, int n) {
  const int base = (c < 3 ? 0 : 1) * 4 + order;
  int d = kMClassNone;
  if (b != kMClassNone && n != kMClassNone) d = (b + n + 1) / 2;
  else if (b != kMClassNone) d = b;
  else if (n != kMClassNone) d = n;
  return (base * 10 + a) * 10 + d;
}
size_t motionBlockBytes(const Motion& m, uint32_t k0, uint32_t k1, std::vector<IntContext>* carried, bool rest = false) {
  const uint32_t K = k1 - k0;
  std::vector<IntContext> fresh(2 * 4 * 100);
  std::vector<IntContext>& ctx = carried ? *carried : fresh;
  IntContext pred_ctx[2];
  std::vector<int32_t> cur(6 * static_cast<size_t>(K)), prev(6 * static_cast<size_t>(K));
  RangeEncoder rc;
  for (uint32_t p = 0; p < m.part_count; ++p) {
    for (int c = 0; c < 6; ++c) {
      const int32_t* q = (c < 3 ? m.rot.data() : m.trans.data()) + m.at(p, 0) + (c % 3);
      int best = 0;
      uint64_t best_cost = UINT64_MAX;
      for (int order = 0; order < 4; ++order) {
        uint64_t cost = 0;
        for (uint32_t k = k0; k < k1; ++k) {
          const int32_t d = static_cast<int32_t>(q[3 * k] - predictKnot(q, k, k0, order, rest));
          if (d != 0) cost += 1 + 2 * static_cast<uint64_t>(magnitudeClass(d));
        }
        if (cost < best_cost) best_cost = cost, best = order;
      }
      encodeInt(&rc, &pred_ctx[c < 3 ? 0 : 1], best);
      for (uint32_t k = k0; k < k1; ++k) {
        const uint32_t kk = k - k0;
        const int32_t d = static_cast<int32_t>(q[3 * k] - predictKnot(q, k, k0, best, rest));
        const int a = kk > 0 ? mcap(cur[c * K + kk - 1]) : kMClassNone;
        const int b = c % 3 != 0 ? mcap(cur[(c - 1) * K + kk]) : kMClassNone;
        const int n = p > 0 ? mcap(prev[c * K + kk]) : kMClassNone;
        encodeInt(&rc, &ctx[static_cast<size_t>(motionCtx(c, best, a, b, n))], d);
        cur[c * K + kk] = d;
      }
    }
    cur.swap(prev);
  }
  std::vector<uint8_t> out;
  rc.finish(&out);
  return out.size();
}

// --- Timing ---------------------------------------------------------------------------
int g_reps = 5;
std::vector<int> g_pages = {4, 8, 16, 30};
template <class F>
double bestTime(F f) {
  double best = 1e30;
  for (int r = 0; r < g_reps; ++r) {
    const auto t0 = Clock::now();
    f();
    best = std::min(best, secondsSince(t0));
  }
  return best;
}

void row(const FileData& f, const char* study, const std::string& variant, int P, uint64_t bytes, uint64_t values,
         uint64_t streams, double ns, uint64_t table_bytes, double worst_stream_us) {
  std::printf("%s\t%s\t%s\t%llu\t%s\t%s\t%d\t%llu\t%llu\t%llu\t%.0f\t%llu\t%.1f\n", f.family.c_str(), f.scene.c_str(),
              f.bound.c_str(), static_cast<unsigned long long>(f.file_bytes), study, variant.c_str(), P,
              static_cast<unsigned long long>(bytes), static_cast<unsigned long long>(values),
              static_cast<unsigned long long>(streams), ns, static_cast<unsigned long long>(table_bytes),
              worst_stream_us);
}

[[noreturn]] void die(const std::string& m) {
  std::fprintf(stderr, "page_study: %s\n", m.c_str());
  std::exit(1);
}

// Codes each stream with coder `which` (a, b, c1, c2, d, bT (b with trained init), c2T),
// checks the decode, and returns bytes / values / best total decode ns / worst stream us.
struct CodeResult {
  uint64_t bytes = 0, values = 0;
  double ns = 0, worst_us = 0;
};
struct Trained {
  FastTable fast;
  size_t fast_bytes = 0;
  StaticTable st;
  std::vector<CModel> cinit;
};

// The streams coded with one coder, ready to be decoded again and again.
struct Coded {
  const std::vector<QStream>* streams;
  std::string which;
  const Trained* tr;
  CCoderOpts co;
  const FastTable* finit = nullptr;
  std::vector<std::vector<uint8_t>> enc;
  Scratch sb;
  CScratch sc;
  std::vector<int32_t> out;
  size_t big = 0;  // the stream with the most values
  uint64_t bytes = 0, values = 0;

  Coded(const std::vector<QStream>& ss, const std::string& w, const Trained* t) : streams(&ss), which(w), tr(t) {
    co.model_sign_mant = which == "c2" || which == "c2T";
    co.init = which == "c2T" ? &tr->cinit : nullptr;
    finit = which == "bT" ? &tr->fast : nullptr;
    enc.resize(ss.size());
    for (size_t i = 0; i < ss.size(); ++i) {
      const QStream& s = ss[i];
      if (s.values > ss[big].values) big = i;
      if (s.values == 0) continue;  // an empty page stores nothing
      if (which == "a") {
        encodeA(s, &enc[i]);
      } else if (which == "b" || which == "bT") {
        encodeB(s, finit, &enc[i]);
        std::vector<uint8_t> ref;
        if (which == "b" && (encodeA(s, &ref), ref != enc[i])) die("coder b: not the bytes of the format's coder");
      } else if (which == "c1" || which == "c2" || which == "c2T") {
        encodeC(s, co, &enc[i]);
      } else if (which == "d") {
        encodeD(s, tr->st, &enc[i]);
      } else {
        die("unknown coder " + which);
      }
      bytes += enc[i].size();
      values += s.values;
    }
    for (size_t i = 0; i < ss.size(); ++i) {
      if (ss[i].values == 0) continue;
      decodeOne(i);
      if (out != ss[i].res) die("coder " + which + ": decode mismatch");
    }
  }
  void decodeOne(size_t i) {
    const QStream& s = (*streams)[i];
    if (which == "a") decodeA(s, enc[i], &out);
    else if (which == "b" || which == "bT") decodeB(s, enc[i], finit, &sb, &out);
    else if (which == "d") decodeD(s, enc[i], tr->st, &sc, &out);
    else decodeC(s, enc[i], co, &sc, &out);
  }
  void decodeAll() {
    for (size_t i = 0; i < streams->size(); ++i)
      if ((*streams)[i].values) decodeOne(i);
  }
};

CodeResult codeAll(const std::vector<QStream>& streams, const std::string& which, const Trained* tr, bool timed) {
  Coded cd(streams, which, tr);
  CodeResult r;
  r.bytes = cd.bytes;
  r.values = cd.values;
  if (timed && cd.values) {
    r.ns = 1e9 * bestTime([&] { cd.decodeAll(); });
    r.worst_us = 1e6 * bestTime([&] { cd.decodeOne(cd.big); });
  }
  return r;
}

}  // namespace

// The term fields' share of 'SEGR' ("Stream_Term_Counts" and the term fields, spec §8.13):
// the Segment_Stream of s without its fixed part, minus a stream of its q values alone (one
// range coder codes both, so the split is exact to a few bytes). With P > 0, the same for
// each page of P frames as a segment of its own (the page's terms, the slots kept), summed.
uint64_t fieldBytes(const Segment& s, int P) {
  auto one = [](const Segment& t) -> uint64_t {
    std::vector<uint8_t> all, q;
    encodeSegmentStream(t, &all);
    const std::vector<int64_t> pred = hermitePredictors(t);
    encodeQStream(qResiduals(t, pred), qTermInfo(t, pred), &q);
    return all.size() - kSegmentFixedSize - q.size();
  };
  if (P == 0) return one(s);
  const uint32_t n = s.frame_end - s.frame_begin;
  const int np = std::max<int>(1, static_cast<int>((n + P - 1) / P));
  const std::vector<int64_t> fr = termFrames(s);
  uint64_t sum = 0;
  for (int p = 0; p < np; ++p) {
    Segment t;
    t.t0 = s.t0, t.t1 = s.t1, t.frame_begin = s.frame_begin, t.frame_end = s.frame_end;
    t.term_offsets.push_back(0);
    for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot) {
      for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i)
        if (std::min<int>(static_cast<int>(fr[i] / P), np - 1) == p) t.terms.push_back(s.terms[i]);
      t.term_offsets.push_back(static_cast<uint32_t>(t.terms.size()));
    }
    sum += one(t);
  }
  return sum;
}

// The q streams of every non-grid segment of e: whole segments (P = 0) or pages of P frames.
std::vector<QStream> buildStreams(const Encoded& e, int P, int mode, const RestRef* rest) {
  std::vector<QStream> ps;
  KnotMap prev;  // mode 4: the previous non-grid segment's last coded Hermite / Value term per chain
  bool have_prev = false;
  for (const Segment& s : e.segments) {
    if (s.grid) {
      have_prev = false;  // a grid segment between: no chain continues through it
      prev.clear();
      continue;
    }
    KnotMap last;
    if (mode == 4)
      for (size_t slot = 0; slot + 1 < s.term_offsets.size(); ++slot)
        for (uint32_t i = s.term_offsets[slot]; i < s.term_offsets[slot + 1]; ++i)
          if (s.terms[i].time >= TimeKind::HermiteStart && timeKindHasCoefficients(s.terms[i].time))
            last[std::make_pair(slot, int(s.terms[i].basis))] = s.terms[i];
    const KnotMap* pv = have_prev ? &prev : nullptr;
    if (P == 0) {
      ps.push_back(makeStream(s, {}, -1, mode, rest, pv));
      prev.swap(last);
      have_prev = true;
      continue;
    }
    const uint32_t n = s.frame_end - s.frame_begin;
    const int np = std::max<int>(1, static_cast<int>((n + P - 1) / P));
    const std::vector<int64_t> fr = termFrames(s);
    std::vector<int> page(s.terms.size());
    for (size_t i = 0; i < fr.size(); ++i) page[i] = std::min<int>(static_cast<int>(fr[i] / P), np - 1);
    for (int p = 0; p < np; ++p) ps.push_back(makeStream(s, page, p, mode, rest, pv));
    prev.swap(last);
    have_prev = true;
  }
  return ps;
}

bool loadFile(const std::string& in, FileData* f) {
  size_t c1 = in.find(':'), c2 = in.find(':', c1 + 1), c3 = in.find(':', c2 + 1);
  if (c3 == std::string::npos) die("argument not FAMILY:SCENE:BOUND:FILE: " + in);
  f->family = in.substr(0, c1);
  f->scene = in.substr(c1 + 1, c2 - c1 - 1);
  f->bound = in.substr(c2 + 1, c3 - c2 - 1);
  f->path = in.substr(c3 + 1);
  std::vector<uint8_t> bytes;
  Status st = readFile(f->path, &bytes);
  if (st.ok()) st = readEncoded(bytes.data(), bytes.size(), &f->e);
  if (!st.ok()) die(f->path + ": " + st.toString());
  f->file_bytes = bytes.size();
  return true;
}

int main(int argc, char** argv) {
  bool timed = false;
  bool pages = true, motn = true;
  bool speed = false;  // only: decode speeds, every coder timed in turn within each run
  bool fields = false;  // only: the term fields' bytes, whole segments and pages
  std::vector<std::string> inputs;
  for (int a = 1; a < argc; ++a) {
    const std::string s = argv[a];
    if (s == "--time") timed = true;
    else if (s == "--reps" && a + 1 < argc) g_reps = std::atoi(argv[++a]);
    else if (s == "--no-pages") pages = false;
    else if (s == "--pages" && a + 1 < argc) {  // comma-separated page lengths
      g_pages.clear();
      for (const char* q = argv[++a]; *q;) {
        g_pages.push_back(std::atoi(q));
        while (*q && *q != ',') ++q;
        if (*q) ++q;
      }
    }
    else if (s == "--no-motn") motn = false;
    else if (s == "--speed") speed = true;
    else if (s == "--fields") fields = true;
    else inputs.push_back(s);
  }
  std::printf("family\tscene\tbound\tfile_bytes\tstudy\tvariant\tP\tbytes\tvalues\tstreams\tdecode_ns\ttable_bytes\tworst_stream_us\n");
  // Leave-one-out tables (a table built into the decoder, 0 bytes in a file): per file the
  // class counts of each stream layout; a file is coded with the sum over the other files.
  // Layouts: "seg" whole segments, "seg-rest" whole with the frame-0 reference, "P-rest" pages.
  std::vector<std::map<std::string, Counts>> file_counts(inputs.size());
  std::map<std::string, Counts> total_counts;
  auto addCounts = [](Counts* a, const Counts& b, int sign) {
    if (a->empty()) { a->resize(kCtx); for (auto& x : *a) x.fill(0); }
    for (int c = 0; c < kCtx; ++c)
      for (int i = 0; i < kSymbols; ++i) (*a)[c][i] += sign * b[c][i];
  };
  for (size_t fi = 0; fi < inputs.size(); ++fi) {
    FileData f;
    loadFile(inputs[fi], &f);
    const RestRef rest = restRef(f.e);
    file_counts[fi]["seg"] = countStatic(buildStreams(f.e, 0, 0, &rest));
    file_counts[fi]["seg-rest"] = countStatic(buildStreams(f.e, 0, 3, &rest));
    if (pages)
      for (int P : g_pages) {
        file_counts[fi][std::to_string(P) + "-rest"] = countStatic(buildStreams(f.e, P, 3, &rest));
        file_counts[fi][std::to_string(P) + "-prevseg"] = countStatic(buildStreams(f.e, P, 4, &rest));
      }
    for (auto& kv : file_counts[fi]) addCounts(&total_counts[kv.first], kv.second, 1);
  }
  auto looTable = [&](size_t fi, const std::string& key) {
    Counts c = total_counts[key];
    if (inputs.size() > 1) addCounts(&c, file_counts[fi][key], -1);
    return tableFromCounts(c);
  };
  for (size_t fi = 0; fi < inputs.size(); ++fi) {
    const std::string& in = inputs[fi];
    FileData f;
    loadFile(in, &f);
    std::fprintf(stderr, "%s %s\n", f.scene.c_str(), f.bound.c_str());

    if (fields) {
      uint64_t terms = 0;
      for (const Segment& s : f.e.segments) terms += s.terms.size();
      std::vector<int> ps = {0};
      ps.insert(ps.end(), g_pages.begin(), g_pages.end());
      for (int P : ps) {
        uint64_t b = 0, streams = 0;
        for (const Segment& s : f.e.segments) {
          if (s.grid) continue;
          b += fieldBytes(s, P);
          streams += P == 0 ? 1 : std::max<uint32_t>(1, (s.frame_end - s.frame_begin + P - 1) / P);
        }
        row(f, "fields", "fields", P, b, terms, streams, 0, 0, 0);
      }
      std::fflush(stdout);
      continue;
    }
    if (speed) {
      // Every configuration is decoded once per run, in turn, so that a change of the
      // machine's load hits them alike; the best of g_reps runs is kept.
      const RestRef rest = restRef(f.e);
      std::map<std::string, std::vector<QStream>> sets;
      std::map<std::string, Trained> trs;
      sets["0"] = buildStreams(f.e, 0, 0, nullptr);
      trs["0"].st = trainStatic(sets["0"]);
      trs["0L"].st = looTable(fi, "seg");
      for (int P : g_pages) {
        const std::string k = std::to_string(P) + "-rest";
        sets[k] = buildStreams(f.e, P, 3, &rest);
        trs[k].st = trainStatic(sets[k]);
        trs[k + "L"].st = looTable(fi, k);
        trs[k + "L"].cinit = trainC(trs[k + "L"].st);
      }
      struct Cfg { std::string label; int P; std::unique_ptr<Coded> c; double all = 1e30, big = 1e30; };
      std::vector<Cfg> cfgs;
      for (const char* c : {"a", "b", "c1", "c2", "d"})
        cfgs.push_back({c, 0, std::make_unique<Coded>(sets["0"], c, &trs["0"])});
      cfgs.push_back({"dL", 0, std::make_unique<Coded>(sets["0"], "d", &trs["0L"])});
      for (int P : g_pages) {
        const std::string k = std::to_string(P) + "-rest";
        cfgs.push_back({"a-rest", P, std::make_unique<Coded>(sets[k], "a", &trs[k])});
        cfgs.push_back({"c1-rest", P, std::make_unique<Coded>(sets[k], "c1", &trs[k])});
        cfgs.push_back({"d-rest", P, std::make_unique<Coded>(sets[k], "d", &trs[k])});
        cfgs.push_back({"dL-rest", P, std::make_unique<Coded>(sets[k], "d", &trs[k + "L"])});
        cfgs.push_back({"c2L-rest", P, std::make_unique<Coded>(sets[k], "c2T", &trs[k + "L"])});
      }
      for (int rep = 0; rep < g_reps; ++rep)
        for (Cfg& c : cfgs) {
          auto t0 = Clock::now();
          c.c->decodeAll();
          c.all = std::min(c.all, secondsSince(t0));
          t0 = Clock::now();
          c.c->decodeOne(c.c->big);
          c.big = std::min(c.big, secondsSince(t0));
        }
      for (Cfg& c : cfgs)
        row(f, "speed", c.label, c.P, c.c->bytes, c.c->values, c.c->streams->size(), 1e9 * c.all, 0, 1e6 * c.big);
      std::fflush(stdout);
      continue;
    }
    // Whole segments.
    const std::vector<QStream> whole = buildStreams(f.e, 0, 0, nullptr);
    Trained tr;
    tr.st = trainStatic(whole);
    tr.fast = trainFast(whole, &tr.fast_bytes);
    tr.cinit = trainC(tr.st);
    // Question 1: coders on whole segments.
    for (const char* c : {"a", "b", "c1", "c2", "d"}) {
      const CodeResult r = codeAll(whole, c, &tr, timed);
      row(f, "q", c, 0, r.bytes, r.values, whole.size(), r.ns, std::string(c) == "d" ? tr.st.bytes : 0, r.worst_us);
    }
    const RestRef rest = restRef(f.e);
    {  // what a decoder holds for the frame-0 reference: its values as int32
      uint64_t n = 0;
      for (const auto& kv : rest.start) n += static_cast<uint64_t>(timeKindCoefficientCount(kv.second.time));
      row(f, "ref", "rest-held", 0, 4 * n, n, f.e.header.vertex_count, 0, 0, 0);
    }
    {  // leave-one-out tables: d and c2 initialised from them, no table in the file
      Trained lt;
      lt.st = looTable(fi, "seg");
      lt.cinit = trainC(lt.st);
      for (const char* c : {"d", "c2T"}) {
        const CodeResult r = codeAll(whole, c, &lt, false);
        row(f, "q", std::string(c) == "d" ? "dL" : "c2L", 0, r.bytes, r.values, whole.size(), 0, 0, 0);
      }
      Trained lr;
      lr.st = looTable(fi, "seg-rest");
      const std::vector<QStream> wr = buildStreams(f.e, 0, 3, &rest);
      const CodeResult r = codeAll(wr, "d", &lr, false);
      row(f, "q", "dL-rest", 0, r.bytes, r.values, wr.size(), 0, 0, 0);
    }
    {  // whole segments with the frame-0 reference (no pages)
      const std::vector<QStream> wr = buildStreams(f.e, 0, 3, &rest);
      Trained wt;
      wt.st = trainStatic(wr);
      for (const char* c : {"a", "d"}) {
        const CodeResult r = codeAll(wr, c, &wt, false);
        row(f, "q", std::string(c) + "-rest", 0, r.bytes, r.values, wr.size(), 0, std::string(c) == "d" ? wt.st.bytes : 0, 0);
      }
    }
    // Question 2: pages of P frames.
    if (pages)
      for (int P : g_pages) {
        for (int mode = 0; mode < 5; ++mode) {
          const std::vector<QStream> ps = buildStreams(f.e, P, mode, &rest);
          const std::string suffix = mode == 1 ? "" : mode == 0 ? "-keeppred" : mode == 2 ? "-keyed" : mode == 3 ? "-rest" : "-prevseg";
          // The trained tables (stored once per file) from the streams they code: a page's
          // first term of a curve and axis has no neighbour, unlike in a whole segment.
          Trained pt;
          pt.st = trainStatic(ps);
          pt.fast = trainFast(ps, &pt.fast_bytes);
          pt.cinit = trainC(pt.st);
          if (mode >= 3) {  // leave-one-out tables
            Trained lt;
            lt.st = looTable(fi, std::to_string(P) + (mode == 3 ? "-rest" : "-prevseg"));
            lt.cinit = trainC(lt.st);
            for (const char* c : {"d", "c2T"}) {
              const CodeResult r = codeAll(ps, c, &lt, timed);
              row(f, "page", std::string(c) == "d" ? "dL" + suffix : "c2L" + suffix, P, r.bytes, r.values, ps.size(), r.ns, 0,
                  r.worst_us);
            }
          }
          for (const char* c : {"a", "bT", "c1", "c2", "c2T", "d"}) {
            if (mode != 1 && std::string(c) != "a" && std::string(c) != "d" && !(mode >= 3 && std::string(c) == "c2T")) continue;
            const CodeResult r = codeAll(ps, c, &pt, timed && (mode == 1 || mode == 3));  // mode 4 decodes as 3
            const std::string cs = c;
            const uint64_t tb = cs == "bT" ? pt.fast_bytes : (cs == "c2T" || cs == "d") ? pt.st.bytes : 0;
            row(f, "page", cs + suffix, P, r.bytes, r.values, ps.size(), r.ns, tb, r.worst_us);
          }
        }
      }
    // Question 3: 'MOTN' in blocks of B knots.
    if (motn && !f.e.motion.empty()) {
      std::vector<uint8_t> ref;
      encodeMotionStream(f.e.motion, &ref);
      const uint32_t K = f.e.motion.knot_count;
      row(f, "motn", "whole", 0, ref.size(), 6ull * f.e.motion.part_count * K, 1, 0, 0, 0);
      for (uint32_t B : {8u, 16u, 32u, 64u}) {
        uint64_t fresh = 0, carried = 0, blocks = 0, rested = 0;
        std::vector<IntContext> cc(2 * 4 * 100);
        for (uint32_t k0 = 0; k0 < K; k0 += B, ++blocks) {
          const uint32_t k1 = std::min(K, k0 + B);
          fresh += motionBlockBytes(f.e.motion, k0, k1, nullptr);
          carried += motionBlockBytes(f.e.motion, k0, k1, &cc);
          rested += motionBlockBytes(f.e.motion, k0, k1, nullptr, true);
        }
        row(f, "motn", "blocks-rest", static_cast<int>(B), rested, 6ull * f.e.motion.part_count * K, blocks, 0, 0, 0);
        row(f, "motn", "blocks", static_cast<int>(B), fresh, 6ull * f.e.motion.part_count * K, blocks, 0, 0, 0);
        row(f, "motn", "blocks-keepctx", static_cast<int>(B), carried, 6ull * f.e.motion.part_count * K, blocks, 0, 0, 0);
      }
    }
    std::fflush(stdout);
  }
  return 0;
}
