#include "tools/bench/draco_frames.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <unordered_map>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/core/encoder_buffer.h>
#include <draco/mesh/mesh.h>

namespace pdeanim::bench {

double dracoQuantizationError(const float* p, uint32_t vertex_count, int bits) {
  if (vertex_count == 0) return 0.0;
  float mn[3] = {p[0], p[1], p[2]}, mx[3] = {p[0], p[1], p[2]};
  for (uint32_t v = 1; v < vertex_count; ++v)
    for (int a = 0; a < 3; ++a) {
      mn[a] = std::min(mn[a], p[3 * v + a]);
      mx[a] = std::max(mx[a], p[3 * v + a]);
    }
  float range = 0.0f;
  for (int a = 0; a < 3; ++a) range = std::max(range, mx[a] - mn[a]);
  if (range == 0.0f) range = 1.0f;
  const float max_q = static_cast<float>((1u << bits) - 1u);
  const float inv_delta = max_q / range, delta = range / max_q;  // as draco::Quantizer / Dequantizer
  double worst = 0.0;
  for (uint32_t v = 0; v < vertex_count; ++v) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const float x = p[3 * v + a] - mn[a];
      const int32_t q = static_cast<int32_t>(std::floor(x * inv_delta + 0.5f));
      const float back = static_cast<float>(q) * delta + mn[a];
      const double d = static_cast<double>(back) - p[3 * v + a];
      d2 += d * d;
    }
    worst = std::max(worst, d2);
  }
  return std::sqrt(worst);
}

namespace {

Status encodePositions(const Animation& anim, const float* p, int bits, int speed, std::vector<uint8_t>* out) {
  draco::Mesh mesh;
  mesh.set_num_points(anim.vertex_count);
  draco::GeometryAttribute ga;
  ga.Init(draco::GeometryAttribute::POSITION, nullptr, 3, draco::DT_FLOAT32, false, sizeof(float) * 3, 0);
  const int att_id = mesh.AddAttribute(ga, true, anim.vertex_count);
  draco::PointAttribute* att = mesh.attribute(att_id);
  for (uint32_t v = 0; v < anim.vertex_count; ++v) att->SetAttributeValue(draco::AttributeValueIndex(v), p + 3 * v);
  for (size_t t = 0; t + 2 < anim.triangles.size(); t += 3) {
    draco::Mesh::Face face;
    for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(anim.triangles[t + k]);
    mesh.AddFace(face);
  }
  draco::Encoder encoder;
  encoder.SetSpeedOptions(speed, speed);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, bits);
  encoder.SetEncodingMethod(anim.triangles.empty() ? static_cast<int>(draco::POINT_CLOUD_SEQUENTIAL_ENCODING)
                                                   : static_cast<int>(draco::MESH_EDGEBREAKER_ENCODING));
  draco::EncoderBuffer buffer;
  const draco::Status s = anim.triangles.empty() ? encoder.EncodePointCloudToBuffer(mesh, &buffer)
                                                 : encoder.EncodeMeshToBuffer(mesh, &buffer);
  if (!s.ok()) return Status(ErrorCode::Internal, std::string("draco encode: ") + s.error_msg_string());
  out->assign(buffer.data(), buffer.data() + buffer.size());
  return Status();
}

}  // namespace

Status dracoEncodeFrames(const Animation& anim, double bound_abs, int speed, DracoFrames* out) {
  *out = DracoFrames();
  const auto start = std::chrono::steady_clock::now();
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    int bits = 1;
    while (bits < kMaxDracoBits && dracoQuantizationError(anim.frame(f), anim.vertex_count, bits) > bound_abs) ++bits;
    out->max_error = std::max(out->max_error, dracoQuantizationError(anim.frame(f), anim.vertex_count, bits));
    std::vector<uint8_t> buf;
    PDEANIM_RETURN_IF_ERROR(encodePositions(anim, anim.frame(f), bits, speed, &buf));
    out->total_bytes += buf.size();
    out->frames.push_back(std::move(buf));
    out->bits.push_back(bits);
  }
  out->encode_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

void weldIdenticalVertices(const Animation& anim, Animation* welded, std::vector<uint32_t>* source_to_welded) {
  const uint32_t V = anim.vertex_count;
  auto same = [&](uint32_t a, uint32_t b) {
    for (uint32_t f = 0; f < anim.frame_count; ++f)
      if (std::memcmp(anim.frame(f) + 3 * a, anim.frame(f) + 3 * b, 3 * sizeof(float)) != 0) return false;
    return true;
  };
  std::vector<uint64_t> hash(V, 1469598103934665603ull);  // FNV-1a over each trajectory's bytes
  for (uint32_t f = 0; f < anim.frame_count; ++f) {
    const uint8_t* p = reinterpret_cast<const uint8_t*>(anim.frame(f));
    for (uint32_t v = 0; v < V; ++v)
      for (int k = 0; k < 12; ++k) hash[v] = (hash[v] ^ p[12 * static_cast<size_t>(v) + k]) * 1099511628211ull;
  }
  std::unordered_map<uint64_t, std::vector<uint32_t>> reps;  // hash -> welded vertices' first source vertex
  std::vector<uint32_t> first;                               // welded vertex -> its first source vertex
  source_to_welded->assign(V, 0);
  for (uint32_t v = 0; v < V; ++v) {
    std::vector<uint32_t>& bucket = reps[hash[v]];
    uint32_t w = UINT32_MAX;
    for (uint32_t cand : bucket)
      if (same(first[cand], v)) w = cand;
    if (w == UINT32_MAX) {
      w = static_cast<uint32_t>(first.size());
      first.push_back(v);
      bucket.push_back(w);
    }
    (*source_to_welded)[v] = w;
  }
  *welded = Animation();
  welded->vertex_count = static_cast<uint32_t>(first.size());
  welded->frame_count = anim.frame_count;
  welded->fps = anim.fps;
  welded->triangles.reserve(anim.triangles.size());
  for (uint32_t t : anim.triangles) welded->triangles.push_back((*source_to_welded)[t]);
  welded->positions.resize(static_cast<size_t>(welded->vertex_count) * 3 * anim.frame_count);
  for (uint32_t f = 0; f < anim.frame_count; ++f)
    for (uint32_t w = 0; w < welded->vertex_count; ++w)
      std::memcpy(welded->frame(f) + 3 * w, anim.frame(f) + 3 * first[w], 3 * sizeof(float));
}

Status dracoDecodeFrame(const std::vector<uint8_t>& buffer, std::vector<float>* positions, uint32_t* vertices) {
  draco::DecoderBuffer db;
  db.Init(reinterpret_cast<const char*>(buffer.data()), buffer.size());
  draco::Decoder decoder;
  auto result = decoder.DecodePointCloudFromBuffer(&db);
  if (!result.ok()) return Status(ErrorCode::Corrupt, std::string("draco decode: ") + result.status().error_msg_string());
  std::unique_ptr<draco::PointCloud> pc = std::move(result).value();
  const draco::PointAttribute* att = pc->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (!att) return Status(ErrorCode::Corrupt, "draco decode: no positions");
  *vertices = pc->num_points();
  positions->resize(3 * static_cast<size_t>(pc->num_points()));
  for (draco::PointIndex i(0); i < pc->num_points(); ++i)
    att->GetMappedValue(i, positions->data() + 3 * i.value());
  return Status();
}

Status dracoPointOrder(const Animation& anim, int speed, std::vector<uint32_t>* order) {
  const uint32_t V = anim.vertex_count;
  std::vector<float> probe(3 * static_cast<size_t>(V), 0.0f);
  for (uint32_t v = 0; v < V; ++v) probe[3 * v] = static_cast<float>(v);
  // Quantization step (V - 1) / (2^bits - 1) < 0.5 recovers every index exactly.
  int bits = 2;
  while (bits < 30 && (static_cast<double>(V) - 1) / ((1u << bits) - 1u) >= 0.25) ++bits;
  std::vector<uint8_t> buf;
  PDEANIM_RETURN_IF_ERROR(encodePositions(anim, probe.data(), bits, speed, &buf));
  std::vector<float> decoded;
  uint32_t n = 0;
  PDEANIM_RETURN_IF_ERROR(dracoDecodeFrame(buf, &decoded, &n));
  order->resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    const long v = std::lround(decoded[3 * i]);
    if (v < 0 || v >= static_cast<long>(V)) return Status(ErrorCode::Internal, "draco probe: index out of range");
    (*order)[i] = static_cast<uint32_t>(v);
  }
  return Status();
}

}  // namespace pdeanim::bench
