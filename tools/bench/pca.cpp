#include "tools/bench/pca.h"

#include <zstd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <new>
#include <string>

namespace pdeanim::bench {
namespace {

constexpr int kZstdLevel = 19;
constexpr float kQ = 32767.0f;  // 16-bit signed, symmetric

// Little-endian byte writer/reader for the two baseline files.
struct Writer {
  std::vector<uint8_t> out;
  void u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  void f32(float f) {
    uint32_t v;
    std::memcpy(&v, &f, 4);
    u32(v);
  }
  void i16(int16_t s) {
    const uint16_t v = static_cast<uint16_t>(s);
    out.push_back(static_cast<uint8_t>(v));
    out.push_back(static_cast<uint8_t>(v >> 8));
  }
};

struct Reader {
  const uint8_t* p;
  size_t n, pos = 0;
  bool ok = true;
  bool need(size_t k) {
    if (k > n - pos) ok = false;
    return ok;
  }
  uint32_t u32() {
    if (!need(4)) return 0;
    const uint32_t v = p[pos] | (p[pos + 1] << 8) | (p[pos + 2] << 16) | (static_cast<uint32_t>(p[pos + 3]) << 24);
    pos += 4;
    return v;
  }
  float f32() {
    const uint32_t v = u32();
    float f;
    std::memcpy(&f, &v, 4);
    return f;
  }
  int16_t i16() {
    if (!need(2)) return 0;
    const uint16_t v = static_cast<uint16_t>(p[pos] | (p[pos + 1] << 8));
    pos += 2;
    return static_cast<int16_t>(v);
  }
};

Status compress(const std::vector<uint8_t>& raw, std::vector<uint8_t>* bytes) {
  bytes->resize(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress(bytes->data(), bytes->size(), raw.data(), raw.size(), kZstdLevel);
  if (ZSTD_isError(n)) return Status(ErrorCode::Internal, std::string("zstd: ") + ZSTD_getErrorName(n));
  bytes->resize(n);
  return Status();
}

Status decompress(const uint8_t* data, size_t size, std::vector<uint8_t>* raw) {
  const unsigned long long n = ZSTD_getFrameContentSize(data, size);
  if (n == ZSTD_CONTENTSIZE_ERROR || n == ZSTD_CONTENTSIZE_UNKNOWN || n > (1ull << 32))
    return Status(ErrorCode::Corrupt, "baseline file: bad zstd frame");
  raw->resize(static_cast<size_t>(n));
  const size_t got = ZSTD_decompress(raw->data(), raw->size(), data, size);
  if (ZSTD_isError(got) || got != n) return Status(ErrorCode::Corrupt, "baseline file: zstd decode failed");
  return Status();
}

int16_t quantize(double x, double scale) {
  if (scale <= 0) return 0;
  return static_cast<int16_t>(std::clamp(std::lround(x / scale * kQ), -32767L, 32767L));
}

// The quantized form both the encoder's search and the file hold.
struct Quantized {
  uint32_t V = 0, F = 0, k = 0;
  std::vector<float> mean, basis_scale, coef_scale;
  std::vector<int16_t> basis, coef;  // k x 3V, k x F (component-major)
};

Quantized quantizeModel(const PcaModel& m, uint32_t k) {
  Quantized q;
  q.V = m.vertex_count;
  q.F = m.frame_count;
  q.k = k;
  const size_t n = 3 * static_cast<size_t>(q.V);
  q.mean.assign(m.mean.begin(), m.mean.end());
  for (uint32_t i = 0; i < k; ++i) {
    double s = 0, c = 0;
    for (size_t j = 0; j < n; ++j) s = std::max(s, std::fabs(m.basis[i * n + j]));
    for (uint32_t f = 0; f < q.F; ++f) c = std::max(c, std::fabs(m.coefficients[f * m.kmax + i]));
    q.basis_scale.push_back(static_cast<float>(s));
    q.coef_scale.push_back(static_cast<float>(c));
    for (size_t j = 0; j < n; ++j) q.basis.push_back(quantize(m.basis[i * n + j], q.basis_scale.back()));
    for (uint32_t f = 0; f < q.F; ++f) q.coef.push_back(quantize(m.coefficients[f * m.kmax + i], q.coef_scale.back()));
  }
  return q;
}

// Frames from the quantized form: mean + C B, in double, stored as float.
void reconstruct(const Quantized& q, std::vector<float>* frames) {
  const size_t n = 3 * static_cast<size_t>(q.V);
  Eigen::MatrixXd B(q.k, n), C(q.F, q.k);
  for (uint32_t i = 0; i < q.k; ++i) {
    const double sb = q.basis_scale[i] / kQ, sc = q.coef_scale[i] / kQ;
    for (size_t j = 0; j < n; ++j) B(i, j) = q.basis[i * n + j] * sb;
    for (uint32_t f = 0; f < q.F; ++f) C(f, i) = q.coef[static_cast<size_t>(i) * q.F + f] * sc;
  }
  Eigen::MatrixXd X = q.k ? Eigen::MatrixXd(C * B) : Eigen::MatrixXd::Zero(q.F, n);
  frames->resize(q.F * n);
  for (uint32_t f = 0; f < q.F; ++f)
    for (size_t j = 0; j < n; ++j) (*frames)[f * n + j] = static_cast<float>(q.mean[j] + X(f, j));
}

double maxError(const Animation& anim, const std::vector<float>& frames) {
  double worst = 0;
  for (size_t i = 0; i + 2 < frames.size(); i += 3) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = static_cast<double>(frames[i + a]) - anim.positions[i + a];
      d2 += d * d;
    }
    worst = std::max(worst, d2);
  }
  return std::sqrt(worst);
}

}  // namespace

Status pcaAnalyze(const Animation& anim, PcaModel* model) {
  try {
    const uint32_t V = anim.vertex_count, F = anim.frame_count;
    const size_t n = 3 * static_cast<size_t>(V);
    if (V == 0 || F == 0) return Status(ErrorCode::InvalidArgument, "pca: empty animation");
    *model = PcaModel();
    model->vertex_count = V;
    model->frame_count = F;
    Eigen::MatrixXd A(F, n);
    for (uint32_t f = 0; f < F; ++f)
      for (size_t j = 0; j < n; ++j) A(f, j) = anim.frame(f)[j];
    const Eigen::RowVectorXd mean = A.colwise().mean();
    A.rowwise() -= mean;
    model->mean.assign(mean.data(), mean.data() + n);
    // Gram trick: eigenvectors u of A A^T (F x F) give the principal directions
    // A^T u / sigma with sigma^2 the eigenvalue.
    const Eigen::MatrixXd G = A * A.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G);
    if (es.info() != Eigen::Success) return Status(ErrorCode::Internal, "pca: eigen-decomposition failed");
    const Eigen::VectorXd& lambda = es.eigenvalues();  // ascending
    const double top = std::max(lambda.maxCoeff(), 0.0);
    uint32_t kmax = 0;
    for (int i = static_cast<int>(F) - 1; i >= 0; --i)
      if (lambda(i) > top * 1e-14 && lambda(i) > 0) ++kmax;
    kmax = std::min(kmax, F > 0 ? F - 1 : 0);
    model->kmax = kmax;
    model->basis.resize(kmax * n);
    model->coefficients.assign(static_cast<size_t>(F) * kmax, 0.0);
    for (uint32_t i = 0; i < kmax; ++i) {
      const int col = static_cast<int>(F) - 1 - static_cast<int>(i);
      const double sigma = std::sqrt(lambda(col));
      const Eigen::VectorXd u = es.eigenvectors().col(col);
      const Eigen::VectorXd b = A.transpose() * u / sigma;
      for (size_t j = 0; j < n; ++j) model->basis[i * n + j] = b(j);
      for (uint32_t f = 0; f < F; ++f) model->coefficients[f * kmax + i] = sigma * u(f);
    }
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, "pca: out of memory");
  }
}

Status pcaEncode(const PcaModel& model, const std::vector<uint32_t>& triangles, uint32_t k,
                 std::vector<uint8_t>* bytes) {
  if (k > model.kmax) return Status(ErrorCode::InvalidArgument, "pca: k above the rank");
  const Quantized q = quantizeModel(model, k);
  Writer w;
  for (char c : std::string("PCA1")) w.out.push_back(static_cast<uint8_t>(c));
  w.u32(q.V);
  w.u32(q.F);
  w.u32(q.k);
  w.u32(static_cast<uint32_t>(triangles.size()));
  for (float m : q.mean) w.f32(m);
  for (uint32_t i = 0; i < k; ++i) w.f32(q.basis_scale[i]);
  for (uint32_t i = 0; i < k; ++i) w.f32(q.coef_scale[i]);
  for (int16_t s : q.basis) w.i16(s);
  for (int16_t s : q.coef) w.i16(s);
  for (uint32_t t : triangles) w.u32(t);
  return compress(w.out, bytes);
}

Status pcaDecode(const uint8_t* data, size_t size, Animation* anim) {
  std::vector<uint8_t> raw;
  PDEANIM_RETURN_IF_ERROR(decompress(data, size, &raw));
  Reader r{raw.data(), raw.size()};
  if (raw.size() < 20 || std::memcmp(raw.data(), "PCA1", 4) != 0) return Status(ErrorCode::BadMagic, "not a PCA file");
  r.pos = 4;
  Quantized q;
  q.V = r.u32();
  q.F = r.u32();
  q.k = r.u32();
  const uint32_t T = r.u32();
  const size_t n = 3 * static_cast<size_t>(q.V);
  // Every count is checked against the bytes that remain before allocating.
  const double need = 4.0 * n + 8.0 * q.k + 2.0 * q.k * n + 2.0 * q.k * q.F + 4.0 * T;
  if (need != static_cast<double>(raw.size() - r.pos) || q.k >= std::max<uint32_t>(q.F, 1))
    return Status(ErrorCode::Corrupt, "PCA file: sizes do not match");
  for (size_t j = 0; j < n; ++j) q.mean.push_back(r.f32());
  for (uint32_t i = 0; i < q.k; ++i) q.basis_scale.push_back(r.f32());
  for (uint32_t i = 0; i < q.k; ++i) q.coef_scale.push_back(r.f32());
  q.basis.resize(q.k * n);
  for (auto& s : q.basis) s = r.i16();
  q.coef.resize(static_cast<size_t>(q.k) * q.F);
  for (auto& s : q.coef) s = r.i16();
  Animation out;
  out.vertex_count = q.V;
  out.frame_count = q.F;
  out.triangles.resize(T);
  for (auto& t : out.triangles) {
    t = r.u32();
    if (t >= q.V) return Status(ErrorCode::Corrupt, "PCA file: index out of range");
  }
  if (!r.ok) return Status(ErrorCode::Truncated, "PCA file truncated");
  reconstruct(q, &out.positions);
  *anim = std::move(out);
  return Status();
}

Status pcaEncodeForBound(const PcaModel& model, const Animation& anim, double bound_abs, PcaResult* result) {
  *result = PcaResult();
  std::vector<float> frames;
  auto error = [&](uint32_t k) {
    reconstruct(quantizeModel(model, k), &frames);
    return maxError(anim, frames);
  };
  uint32_t lo = 0, hi = model.kmax;
  double hi_err = error(hi);
  if (hi_err > bound_abs) {
    result->k = hi;
    result->max_error = hi_err;
    result->meets = false;
  } else {
    // Invariant: error(hi) <= bound; find the smallest such k in [lo, hi].
    while (lo < hi) {
      const uint32_t mid = lo + (hi - lo) / 2;
      const double e = error(mid);
      if (e <= bound_abs) {
        hi = mid;
        hi_err = e;
      } else {
        lo = mid + 1;
      }
    }
    result->k = hi;
    result->max_error = hi_err;
    result->meets = true;
  }
  return pcaEncode(model, anim.triangles, result->k, &result->bytes);
}

Status rawZstdEncode(const Animation& anim, std::vector<uint8_t>* bytes) {
  Writer w;
  for (char c : std::string("RAWZ")) w.out.push_back(static_cast<uint8_t>(c));
  w.u32(anim.vertex_count);
  w.u32(anim.frame_count);
  w.u32(static_cast<uint32_t>(anim.triangles.size()));
  w.f32(static_cast<float>(anim.fps));
  w.out.reserve(w.out.size() + 4 * anim.positions.size() + 4 * anim.triangles.size());
  for (float p : anim.positions) w.f32(p);
  for (uint32_t t : anim.triangles) w.u32(t);
  return compress(w.out, bytes);
}

Status rawZstdDecode(const uint8_t* data, size_t size, Animation* anim) {
  std::vector<uint8_t> raw;
  PDEANIM_RETURN_IF_ERROR(decompress(data, size, &raw));
  if (raw.size() < 20 || std::memcmp(raw.data(), "RAWZ", 4) != 0) return Status(ErrorCode::BadMagic, "not a raw-zstd file");
  Reader r{raw.data(), raw.size()};
  r.pos = 4;
  Animation out;
  out.vertex_count = r.u32();
  out.frame_count = r.u32();
  const uint32_t T = r.u32();
  out.fps = r.f32();
  const double need = 12.0 * out.vertex_count * out.frame_count + 4.0 * T;
  if (need != static_cast<double>(raw.size() - r.pos)) return Status(ErrorCode::Corrupt, "raw-zstd file: sizes do not match");
  out.positions.resize(static_cast<size_t>(out.vertex_count) * out.frame_count * 3);
  for (float& p : out.positions) p = r.f32();
  out.triangles.resize(T);
  for (auto& t : out.triangles) t = r.u32();
  *anim = std::move(out);
  return Status();
}

}  // namespace pdeanim::bench
