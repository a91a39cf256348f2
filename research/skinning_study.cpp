// pdeanim study (issue #8 item 1): plain rigid parts against blended frames (<= 4
// weights per vertex, SSDR-style, Le & Deng 2012). A measurement program, not part of
// the codec: it estimates the rate of each variant with ONE entropy estimator so that
// the variants compare fairly. See research/README.md for the estimator and the
// results.
//
//   pdeanim_skinning_study [--bounds 1e-2,1e-3,1e-4] [--iterations 10] [--two-weights]
//                          [--affine] [--weight-bits 8] SCENE_DIR...
//
// Each SCENE_DIR holds mesh.obj + anim.pc2 (+ meta.json). One row per scene x variant x
// bound on stdout (tab-separated), progress on stderr. Single-threaded.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <vector>

#include "codec/parts.h"
#include "codec/animation.h"
#include "tools/io/animation_io.h"

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using pdeanim::Animation;

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxInfluences = 4;
constexpr int kCandidates = 8;       // bones tried per vertex in the weight solve
int g_weight_bits = 8;  // quantized weights (k-1 stored, the last implied); --weight-bits
constexpr int kCandidateFrameStep = 3;  // frames used to rank the candidate bones

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vector3d pos(const Animation& a, uint32_t f, uint32_t v) {
  const float* p = a.frame(f) + 3 * static_cast<size_t>(v);
  return Vector3d(p[0], p[1], p[2]);
}

// ---------------------------------------------------------------------------------
// The entropy estimator: order-0 Shannon entropy of one stream of integers, in bits
// (N * H, with H from the stream's own histogram).
double streamBits(const std::vector<int64_t>& s) {
  if (s.empty()) return 0;
  std::unordered_map<int64_t, uint64_t> h;
  h.reserve(s.size() / 4 + 16);
  for (int64_t x : s) ++h[x];
  const double n = static_cast<double>(s.size());
  double bits = 0;
  for (const auto& kv : h) bits -= kv.second * std::log2(kv.second / n);
  return bits;
}

// ---------------------------------------------------------------------------------
// A (blended) rigid skin: bones with one transform per frame, x = R p + T (absolute),
// and per vertex up to kMaxInfluences (bone, weight) pairs. Rigid parts = one influence.
struct Influence {
  uint32_t bone;
  double w;
};
struct Skin {
  uint32_t bones = 0;
  std::vector<Matrix3d> r;  // [f * bones + j]
  std::vector<Vector3d> t;
  std::vector<std::vector<Influence>> inf;  // per vertex
  bool affine = false;  // r is a general 3x3 matrix (variant BA) instead of a rotation
};

Matrix3d kabsch(const Matrix3d& h) {
  Eigen::JacobiSVD<Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3d u = svd.matrixU(), v = svd.matrixV();
  Matrix3d d = Matrix3d::Identity();
  d(2, 2) = (v * u.transpose()).determinant() < 0 ? -1.0 : 1.0;
  return v * d * u.transpose();
}

// Blended prediction of vertex v at frame f from rest position p.
Vector3d predict(const Skin& s, uint32_t f, uint32_t v, const Vector3d& p) {
  Vector3d x = Vector3d::Zero();
  for (const Influence& i : s.inf[v]) {
    const size_t k = static_cast<size_t>(f) * s.bones + i.bone;
    x += i.w * (s.r[k] * p + s.t[k]);
  }
  return x;
}

// SSDR bone update (Le & Deng 2012 §4.2): per frame, each bone in turn gets the
// weighted-Procrustes rigid transform that best explains what the other bones leave
// (targets q_v = x_v - sum_{k != j} w_vk (R_k p_v + T_k), weights w_vj^2, points q_v / w_vj).
// With one influence per vertex this is plain per-part Kabsch.
void updateBones(const Animation& a, Skin* s) {
  const uint32_t nv = a.vertex_count, nb = s->bones;
  std::vector<std::vector<std::pair<uint32_t, double>>> members(nb);  // (vertex, weight)
  for (uint32_t v = 0; v < nv; ++v)
    for (const Influence& i : s->inf[v])
      if (i.w > 0) members[i.bone].push_back({v, i.w});
  std::vector<Vector3d> pred(nv), rest(nv);
  for (uint32_t v = 0; v < nv; ++v) rest[v] = pos(a, 0, v);
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    for (uint32_t v = 0; v < nv; ++v) pred[v] = predict(*s, f, v, rest[v]);
    for (uint32_t j = 0; j < nb; ++j) {
      const auto& m = members[j];
      if (m.empty()) continue;
      const size_t k = static_cast<size_t>(f) * nb + j;
      double sa = 0;
      Vector3d cp = Vector3d::Zero(), cy = Vector3d::Zero();
      for (const auto& [v, w] : m) {
        const Vector3d q = pos(a, f, v) - pred[v] + w * (s->r[k] * rest[v] + s->t[k]);
        const double al = w * w;
        sa += al;
        cp += al * rest[v];
        cy += w * q;  // al * (q / w)
      }
      if (sa <= 1e-12) continue;
      cp /= sa;
      cy /= sa;
      Matrix3d h = Matrix3d::Zero();
      for (const auto& [v, w] : m) {
        const Vector3d q = pos(a, f, v) - pred[v] + w * (s->r[k] * rest[v] + s->t[k]);
        h += (w * w) * (rest[v] - cp) * (q / w - cy).transpose();
      }
      // Fewer than 3 vertices: translation only (as codec/parts.cpp does).
      Matrix3d r = m.size() >= 3 ? kabsch(h) : Matrix3d::Identity();
      if (s->affine && m.size() >= 4) {
        // Affine: A (C + mu I) = H^T + mu R, C the weighted rest covariance; the small
        // ridge towards the rigid fit keeps flat or thin bones (cloth) well posed.
        Matrix3d c = Matrix3d::Zero();
        for (const auto& [v, w] : m) c += (w * w) * (rest[v] - cp) * (rest[v] - cp).transpose();
        const double mu = 1e-3 * c.trace() / 3 + 1e-300;
        r = (h.transpose() + mu * r) * (c + mu * Matrix3d::Identity()).inverse();
      }
      const Vector3d t = cy - r * cp;
      for (const auto& [v, w] : m) pred[v] += w * ((r * rest[v] + t) - (s->r[k] * rest[v] + s->t[k]));
      s->r[k] = r;
      s->t[k] = t;
    }
  }
}

// Non-negative least squares (Lawson-Hanson active set) on the normal equations
// G w = h, G symmetric positive semi-definite, n <= kCandidates.
Eigen::VectorXd nnls(const Eigen::MatrixXd& g, const Eigen::VectorXd& h) {
  const int n = static_cast<int>(h.size());
  Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
  std::vector<bool> in(n, false);
  const double tol = 1e-12 * std::max(1.0, g.diagonal().maxCoeff());
  for (int outer = 0; outer < 3 * n; ++outer) {
    const Eigen::VectorXd grad = h - g * w;
    int best = -1;
    for (int i = 0; i < n; ++i)
      if (!in[i] && grad[i] > tol && (best < 0 || grad[i] > grad[best])) best = i;
    if (best < 0) break;
    in[best] = true;
    for (int inner = 0; inner < 3 * n; ++inner) {
      std::vector<int> p;
      for (int i = 0; i < n; ++i)
        if (in[i]) p.push_back(i);
      Eigen::MatrixXd gp(p.size(), p.size());
      Eigen::VectorXd hp(p.size());
      for (size_t r = 0; r < p.size(); ++r) {
        hp[r] = h[p[r]];
        for (size_t c = 0; c < p.size(); ++c) gp(r, c) = g(p[r], p[c]);
      }
      const Eigen::VectorXd z = gp.ldlt().solve(hp);
      bool positive = true;
      for (size_t r = 0; r < p.size(); ++r) positive = positive && z[r] > 0;
      if (positive) {
        w.setZero();
        for (size_t r = 0; r < p.size(); ++r) w[p[r]] = z[r];
        break;
      }
      double alpha = 1.0;
      for (size_t r = 0; r < p.size(); ++r)
        if (z[r] <= 0) alpha = std::min(alpha, w[p[r]] / std::max(1e-300, w[p[r]] - z[r]));
      for (size_t r = 0; r < p.size(); ++r) w[p[r]] += alpha * (z[r] - w[p[r]]);
      for (size_t r = 0; r < p.size(); ++r)
        if (w[p[r]] <= 1e-14) w[p[r]] = 0, in[p[r]] = false;
    }
  }
  return w;
}

// Weights w >= 0, sum w = 1 minimising sum_f |sum_j w_j (R_jf p + T_jf) - x_f|^2 over
// the listed bones. With sum w = 1 the residual is sum_j w_j d_j, d_j = pred_j - x, so
// G = D^T D; the constraint enters as a heavy penalty row (as in SSDR), then renormalised.
std::vector<double> solveWeights(const Animation& a, const Skin& s, uint32_t v, const Vector3d& p,
                                 const std::vector<uint32_t>& bones) {
  const int n = static_cast<int>(bones.size());
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, n);
  std::vector<Vector3d> d(n);
  for (uint32_t f = 0; f < a.frame_count; ++f) {
    const Vector3d x = pos(a, f, v);
    for (int j = 0; j < n; ++j) {
      const size_t k = static_cast<size_t>(f) * s.bones + bones[j];
      d[j] = s.r[k] * p + s.t[k] - x;
    }
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) g(i, j) += d[i].dot(d[j]);
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j) g(i, j) = g(j, i);
  const double lambda = 1e6 * std::max(1e-30, g.diagonal().maxCoeff());
  g.array() += lambda;  // + lambda * 1 1^T
  const Eigen::VectorXd h = Eigen::VectorXd::Constant(n, lambda);
  Eigen::VectorXd w = nnls(g, h);
  const double sum = w.sum();
  std::vector<double> out(n, 0.0);
  if (sum <= 0) {
    out[0] = 1;
    return out;
  }
  for (int j = 0; j < n; ++j) out[j] = w[j] / sum;
  return out;
}

// SSDR weight update: per vertex, rank all bones by how well each alone explains the
// vertex (on every kCandidateFrameStep-th frame), solve over the best kCandidates,
// keep the largest max_weights and re-solve on those.
void updateWeights(const Animation& a, int max_weights, Skin* s) {
  const uint32_t nv = a.vertex_count, nb = s->bones;
  std::vector<std::pair<double, uint32_t>> err(nb);
  for (uint32_t v = 0; v < nv; ++v) {
    const Vector3d p = pos(a, 0, v);
    for (uint32_t j = 0; j < nb; ++j) {
      double e = 0;
      for (uint32_t f = 0; f < a.frame_count; f += kCandidateFrameStep) {
        const size_t k = static_cast<size_t>(f) * nb + j;
        e += (s->r[k] * p + s->t[k] - pos(a, f, v)).squaredNorm();
      }
      err[j] = {e, j};
    }
    const int nc = static_cast<int>(std::min<uint32_t>(kCandidates, nb));
    std::partial_sort(err.begin(), err.begin() + nc, err.end());
    std::vector<uint32_t> cand(nc);
    for (int i = 0; i < nc; ++i) cand[i] = err[i].second;
    std::vector<double> w = solveWeights(a, *s, v, p, cand);
    std::vector<std::pair<double, uint32_t>> ranked;
    for (int i = 0; i < nc; ++i)
      if (w[i] > 0) ranked.push_back({-w[i], cand[i]});
    std::sort(ranked.begin(), ranked.end());
    if (ranked.empty()) ranked.push_back({-1.0, cand[0]});
    if (static_cast<int>(ranked.size()) > max_weights) {
      ranked.resize(max_weights);
      std::vector<uint32_t> keep;
      for (const auto& r : ranked) keep.push_back(r.second);
      const std::vector<double> w2 = solveWeights(a, *s, v, p, keep);
      ranked.clear();
      for (size_t i = 0; i < keep.size(); ++i)
        if (w2[i] > 0) ranked.push_back({-w2[i], keep[i]});
      std::sort(ranked.begin(), ranked.end());
    }
    s->inf[v].clear();
    for (const auto& r : ranked) s->inf[v].push_back({r.second, -r.first});
  }
}

double fitError(const Animation& a, const Skin& s) {  // RMS over vertex-frames, scene units
  double e = 0;
  for (uint32_t f = 0; f < a.frame_count; ++f)
    for (uint32_t v = 0; v < a.vertex_count; ++v) e += (predict(s, f, v, pos(a, 0, v)) - pos(a, f, v)).squaredNorm();
  return std::sqrt(e / (static_cast<double>(a.frame_count) * a.vertex_count));
}

Skin rigidSkin(const Animation& a, const std::vector<uint32_t>& part) {
  Skin s;
  s.bones = 0;
  for (uint32_t p : part) s.bones = std::max(s.bones, p + 1);
  s.r.assign(static_cast<size_t>(a.frame_count) * s.bones, Matrix3d::Identity());
  s.t.assign(static_cast<size_t>(a.frame_count) * s.bones, Vector3d::Zero());
  s.inf.resize(a.vertex_count);
  for (uint32_t v = 0; v < a.vertex_count; ++v) s.inf[v] = {{part[v], 1.0}};
  updateBones(a, &s);  // one-hot weights: per-frame Kabsch per part
  return s;
}

// ---------------------------------------------------------------------------------
// Rate estimate of one model at one bound. Everything the decoder needs is counted:
//   rest  — frame-0 positions p, quantized at step s = 2 bound / sqrt(3) (same for all
//           variants; the no-parts residual uses it as its prediction);
//   bones — pivot (3 floats per bone) + per frame rotation vector and translation of the
//           pivot, quantized like pdeanim (translation 2^floor(log2(0.5 bound)), rotation
//           2^floor(log2(0.5 bound / radius)), radius = max_v w_vj |p_v - c_j|), order-0 entropy of their temporal deltas,
//           one stream per component;
//   skin  — rigid: order-0 entropy of the part labels; blended: entropy of the influence
//           count (1..4), entropy of the bone indices, g_weight_bits per stored weight
//           (count - 1, the last is implied by sum = 1);
//   residual — e = x - prediction (with the quantized rest, bones and weights, as a
//           decoder would have them), quantized at s per coordinate (so |error| <= bound),
//           first-order temporal deltas of the quantized values, order-0 entropy per
//           coordinate stream. "world": e as is; "local": e rotated into the frame of the
//           vertex's largest-weight bone (R^T e), as pdeanim's curves code it.
struct Estimate {
  double rest = 0, bones = 0, skin = 0, res_world = 0, res_local = 0;  // bits
  double rms = 0, max = 0;                                          // of |e|, scene units
};

Estimate estimate(const Animation& a, const Skin* s, double bound) {
  Estimate est;
  const uint32_t nv = a.vertex_count, nf = a.frame_count;
  const double step = 2.0 * bound / std::sqrt(3.0);
  // Rest positions.
  std::vector<Vector3d> rest(nv);
  {
    std::vector<int64_t> q[3];
    for (uint32_t v = 0; v < nv; ++v)
      for (int c = 0; c < 3; ++c) {
        const int64_t k = std::llround(pos(a, 0, v)[c] / step);
        q[c].push_back(k);
        rest[v][c] = k * step;
      }
    for (int c = 0; c < 3; ++c) est.rest += streamBits(q[c]);
  }
  // Quantized bones.
  std::vector<Matrix3d> qr;
  std::vector<Vector3d> qt;
  std::vector<uint32_t> dominant(nv, 0);
  if (s) {
    const uint32_t nb = s->bones;
    std::vector<Vector3d> pivot(nb, Vector3d::Zero());
    std::vector<double> wsum(nb, 0), radius(nb, 0);
    for (uint32_t v = 0; v < nv; ++v)
      for (const Influence& i : s->inf[v]) pivot[i.bone] += i.w * pos(a, 0, v), wsum[i.bone] += i.w;
    for (uint32_t j = 0; j < nb; ++j) pivot[j] = wsum[j] > 0 ? Vector3d(pivot[j] / wsum[j]) : Vector3d::Zero();
    for (uint32_t v = 0; v < nv; ++v) {
      double best = -1;
      for (const Influence& i : s->inf[v]) {
        // A bone's rotation error moves vertex v by w_vj |p_v - c_j| dtheta: the
        // weighted radius (= pdeanim's part radius when w = 1).
        radius[i.bone] = std::max(radius[i.bone], i.w * (pos(a, 0, v) - pivot[i.bone]).norm());
        if (i.w > best) best = i.w, dominant[v] = i.bone;
      }
    }
    const double tstep = std::ldexp(1.0, static_cast<int>(std::floor(std::log2(0.5 * bound))));
    qr.resize(s->r.size());
    qt.resize(s->t.size());
    std::vector<int64_t> streams[12];
    for (uint32_t j = 0; j < nb && s->affine; ++j) {
      // Affine bones: the 9 matrix entries at the rotation step (an entry error da moves
      // a vertex by <= |da| radius), the pivot translation as for rigid bones.
      const double mstep =
          std::ldexp(1.0, static_cast<int>(std::floor(std::log2(0.5 * bound / std::max(radius[j], bound)))));
      int64_t last[12] = {0};
      for (uint32_t f = 0; f < nf; ++f) {
        const size_t k = static_cast<size_t>(f) * nb + j;
        const Vector3d tr = s->r[k] * pivot[j] + s->t[k] - pivot[j];
        Matrix3d qm;
        Vector3d qtr;
        for (int e = 0; e < 12; ++e) {
          const double val = e < 9 ? s->r[k](e / 3, e % 3) : tr[e - 9];
          const double st = e < 9 ? mstep : tstep;
          const int64_t q = std::llround(val / st);
          streams[e].push_back(q - last[e]);
          last[e] = q;
          if (e < 9) qm(e / 3, e % 3) = q * st;
          else qtr[e - 9] = q * st;
        }
        qr[k] = qm;
        qt[k] = pivot[j] + qtr - qm * pivot[j];
      }
    }
    for (uint32_t j = 0; j < nb && !s->affine; ++j) {
      const double rstep =
          std::ldexp(1.0, static_cast<int>(std::floor(std::log2(0.5 * bound / std::max(radius[j], bound)))));
      Vector3d prev = Vector3d::Zero();
      int64_t last[6] = {0, 0, 0, 0, 0, 0};
      for (uint32_t f = 0; f < nf; ++f) {
        const size_t k = static_cast<size_t>(f) * nb + j;
        const Eigen::AngleAxisd aa(s->r[k]);
        Vector3d rv = aa.angle() * aa.axis();
        if (aa.angle() > 1e-12) {  // the equivalent vector nearest the previous frame's
          double bd = (rv - prev).norm();
          for (int turn = -3; turn <= 3; ++turn) {
            const Vector3d c = (aa.angle() + 2 * kPi * turn) * aa.axis();
            if ((c - prev).norm() < bd) bd = (c - prev).norm(), rv = c;
          }
        }
        prev = rv;
        const Vector3d tr = s->r[k] * pivot[j] + s->t[k] - pivot[j];  // x = R (p - c) + c + tr
        Vector3d qrv, qtr;
        for (int c = 0; c < 3; ++c) {
          const int64_t a1 = std::llround(rv[c] / rstep), a2 = std::llround(tr[c] / tstep);
          streams[c].push_back(a1 - last[c]);
          streams[3 + c].push_back(a2 - last[3 + c]);
          last[c] = a1, last[3 + c] = a2;
          qrv[c] = a1 * rstep, qtr[c] = a2 * tstep;
        }
        const double ang = qrv.norm();
        const Matrix3d r = ang > 0 ? Matrix3d(Eigen::AngleAxisd(ang, qrv / ang)) : Matrix3d::Identity();
        qr[k] = r;
        qt[k] = pivot[j] + qtr - r * pivot[j];
      }
    }
    for (auto& st : streams) est.bones += streamBits(st);
    est.bones += 96.0 * nb;  // pivots
    // Skin.
    bool rigid = true;
    for (uint32_t v = 0; v < nv; ++v) rigid = rigid && s->inf[v].size() == 1;
    std::vector<int64_t> count, index;
    for (uint32_t v = 0; v < nv; ++v) {
      count.push_back(static_cast<int64_t>(s->inf[v].size()));
      for (const Influence& i : s->inf[v]) index.push_back(i.bone);
    }
    est.skin = streamBits(index) + (rigid ? 0.0 : streamBits(count));
    if (!rigid) est.skin += g_weight_bits * static_cast<double>(index.size() - count.size());
  }
  // Quantized weights (largest remainder to 2^bits - 1 units, so they sum to 1 exactly).
  std::vector<std::vector<Influence>> qinf;
  if (s) {
    const int units = (1 << g_weight_bits) - 1;
    qinf = s->inf;
    for (auto& inf : qinf) {
      if (inf.size() == 1) {
        inf[0].w = 1;
        continue;
      }
      std::vector<int> u(inf.size());
      std::vector<std::pair<double, size_t>> rem;
      int total = 0;
      for (size_t i = 0; i < inf.size(); ++i) {
        u[i] = static_cast<int>(std::floor(inf[i].w * units));
        total += u[i];
        rem.push_back({-(inf[i].w * units - u[i]), i});
      }
      std::sort(rem.begin(), rem.end());
      for (size_t i = 0; total < units; ++i, ++total) ++u[rem[i % rem.size()].second];
      for (size_t i = 0; i < inf.size(); ++i) inf[i].w = static_cast<double>(u[i]) / units;
    }
  }
  // Residual.
  std::vector<int64_t> world[3], local[3];
  std::vector<int64_t> lastw(3 * static_cast<size_t>(nv), 0), lastl(3 * static_cast<size_t>(nv), 0);
  double sum2 = 0;
  for (uint32_t f = 0; f < nf; ++f)
    for (uint32_t v = 0; v < nv; ++v) {
      Vector3d x = rest[v];
      Matrix3d rot = Matrix3d::Identity();
      if (s) {
        x.setZero();
        for (const Influence& i : qinf[v]) {
          const size_t k = static_cast<size_t>(f) * s->bones + i.bone;
          x += i.w * (qr[k] * rest[v] + qt[k]);
        }
        rot = qr[static_cast<size_t>(f) * s->bones + dominant[v]];
      }
      const Vector3d e = pos(a, f, v) - x;
      const Vector3d el = s && s->affine ? e : Vector3d(rot.transpose() * e);  // affine: world only
      sum2 += e.squaredNorm();
      est.max = std::max(est.max, e.norm());
      for (int c = 0; c < 3; ++c) {
        const int64_t qw = std::llround(e[c] / step), ql = std::llround(el[c] / step);
        world[c].push_back(qw - lastw[3 * v + c]);
        local[c].push_back(ql - lastl[3 * v + c]);
        lastw[3 * v + c] = qw, lastl[3 * v + c] = ql;
      }
    }
  est.rms = std::sqrt(sum2 / (static_cast<double>(nf) * nv));
  for (int c = 0; c < 3; ++c) est.res_world += streamBits(world[c]), est.res_local += streamBits(local[c]);
  return est;
}

std::vector<int> partCandidates(uint32_t v) {  // as codec/encode_file.cpp, without 0
  const int coarse = static_cast<int>(std::max(1u, std::min(64u, v / 16)));
  std::vector<int> c = {coarse};
  if (v < 2048) c.push_back(std::min<int>(static_cast<int>(v), std::max(2 * coarse, 24)));
  return c;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  size_t i = 0;
  while (i < s.size()) {
    size_t j = s.find(',', i);
    if (j == std::string::npos) j = s.size();
    out.push_back(std::atof(s.substr(i, j - i).c_str()));
    i = j + 1;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> bounds = {1e-2, 1e-3, 1e-4};
  int iterations = 10;
  bool two = false, affine = false;
  std::vector<std::string> scenes;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--bounds" && i + 1 < argc) bounds = parseList(argv[++i]);
    else if (arg == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (arg == "--two-weights") two = true;
    else if (arg == "--affine") affine = true;
    else if (arg == "--weight-bits" && i + 1 < argc) g_weight_bits = std::atoi(argv[++i]);
    else if (!arg.empty() && arg[0] == '-') {
      std::fprintf(stderr, "usage: %s [--bounds a,b,..] [--iterations n] [--two-weights] [--affine] [--weight-bits b] SCENE_DIR...\n", argv[0]);
      return 2;
    } else scenes.push_back(arg);
  }
  if (scenes.empty() || bounds.empty() || iterations < 0 || g_weight_bits < 1 || g_weight_bits > 16) {
    std::fprintf(stderr, "usage: %s [--bounds a,b,..] [--iterations n] [--two-weights] [--affine] [--weight-bits b] SCENE_DIR...\n", argv[0]);
    return 2;
  }
  std::printf("scene\tV\tF\tvariant\tparts\tbound\tbpvf_local\tbpvf_world\trest\tbones\tskin\tres_local\tres_world"
              "\trms_over_bound\tmax_over_bound\tfit_s\n");
  for (std::string dir : scenes) {
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    const std::string name = dir.substr(dir.find_last_of('/') + 1);
    Animation a;
    std::string warning;
    const pdeanim::Status st = pdeanim::io::loadAnimation(dir + "/mesh.obj", dir + "/anim.pc2", 60.0, &a, &warning);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", dir.c_str(), st.message().c_str());
      return 1;
    }
    const double diag = pdeanim::frameBounds(a, 0).diagonal();
    const double vf = static_cast<double>(a.vertex_count) * a.frame_count;
    auto row = [&](const char* variant, int parts, double rel, const Estimate& e, double fit_s) {
      const double common = e.rest + e.bones + e.skin;
      std::printf("%s\t%u\t%u\t%s\t%d\t%g\t%.4f\t%.4f\t%.4f\t%.4f\t%.4f\t%.4f\t%.4f\t%.3f\t%.3f\t%.2f\n", name.c_str(),
                  a.vertex_count, a.frame_count, variant, parts, rel, (common + e.res_local) / vf,
                  (common + e.res_world) / vf, e.rest / vf, e.bones / vf, e.skin / vf, e.res_local / vf,
                  e.res_world / vf, e.rms / (rel * diag), e.max / (rel * diag), fit_s);
      std::fflush(stdout);
    };
    for (double rel : bounds) row("R0", 0, rel, estimate(a, nullptr, rel * diag), 0.0);
    for (int parts : partCandidates(a.vertex_count)) {
      auto t0 = std::chrono::steady_clock::now();
      pdeanim::MotionFitOptions o;
      o.parts = static_cast<uint32_t>(parts);
      const std::vector<uint32_t> part = pdeanim::partitionVertices(a, o);
      Skin rigid = rigidSkin(a, part);
      const double rigid_s = seconds(t0);
      std::fprintf(stderr, "%s parts=%d bones=%u rigid rms %.4g (%.1fs)\n", name.c_str(), parts, rigid.bones,
                   fitError(a, rigid), rigid_s);
      for (double rel : bounds) row("R", static_cast<int>(rigid.bones), rel, estimate(a, &rigid, rel * diag), rigid_s);
      std::vector<int> variants = {kMaxInfluences};  // max weights; -1 = affine with kMaxInfluences
      if (two) variants.push_back(2);
      if (affine) variants.push_back(-1);
      for (int var : variants) {
        const int mw = var < 0 ? kMaxInfluences : var;
        t0 = std::chrono::steady_clock::now();
        Skin b = rigid;
        b.affine = var < 0;
        for (int it = 0; it < iterations; ++it) {
          updateWeights(a, mw, &b);
          updateBones(a, &b);
          std::fprintf(stderr, "  B%d%s iter %d rms %.4g (%.1fs)\n", mw, b.affine ? "A" : "", it, fitError(a, b),
                       seconds(t0));
        }
        const double blend_s = seconds(t0);
        const std::string variant = var < 0 ? "BA" : mw == kMaxInfluences ? "B" : "B" + std::to_string(mw);
        for (double rel : bounds)
          row(variant.c_str(), static_cast<int>(b.bones), rel, estimate(a, &b, rel * diag), rigid_s + blend_s);
      }
    }
  }
  return 0;
}
