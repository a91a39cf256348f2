#include "tools/io/frame_sources.h"

#include "tools/io/io_util.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <new>

namespace pdeanim::io {
namespace {

float fromBits(uint32_t bits) {
  float v;
  std::memcpy(&v, &bits, 4);  // a bit cast of one scalar
  return v;
}

// A point cache of fixed-size frames: frame f's 3 * points float32 at data_offset + f *
// 12 * points, little- or big-endian; read with pread (no file position shared).
class CacheFileSource : public FrameSource {
 public:
  ~CacheFileSource() override {
    if (fd_ >= 0) ::close(fd_);
  }
  Status open(const std::string& path) {
    path_ = path;
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) return Status(ErrorCode::Io, path + ": cannot open: " + std::strerror(errno));
    struct stat st;
    if (::fstat(fd_, &st) != 0) return Status(ErrorCode::Io, path + ": cannot determine file size");
    size_ = static_cast<uint64_t>(st.st_size);
    return Status();
  }
  Status readAt(uint64_t offset, size_t bytes, unsigned char* out) const {
    size_t done = 0;
    while (done < bytes) {
      const ssize_t n = ::pread(fd_, out + done, bytes - done, static_cast<off_t>(offset + done));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return Status(ErrorCode::Io, path_ + ": read error at byte " + std::to_string(offset + done));
      done += static_cast<size_t>(n);
    }
    return Status();
  }
  uint32_t vertexCount() const override { return points_; }
  uint32_t frameCount() const override { return frames_; }
  double fps() const override { return fps_; }
  const std::vector<uint32_t>& triangles() const override { return triangles_; }
  Status readFrames(uint32_t first, uint32_t count, float* out) override {
    if (first > frames_ || count > frames_ - first)
      return Status(ErrorCode::InvalidArgument, path_ + ": frames " + std::to_string(first) + " + " +
                                                    std::to_string(count) + " of " + std::to_string(frames_));
    const size_t per = 12ull * points_;
    block_.resize(per);
    for (uint32_t f = 0; f < count; ++f) {
      PDEANIM_RETURN_IF_ERROR(readAt(data_offset_ + static_cast<uint64_t>(first + f) * per, per, block_.data()));
      float* dst = out + 3ull * points_ * f;
      for (size_t i = 0; i < 3ull * points_; ++i) {
        const unsigned char* p = block_.data() + 4 * i;
        const uint32_t bits = big_endian_ ? (uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3])
                                          : (uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0]);
        dst[i] = fromBits(bits);
        if (!std::isfinite(dst[i]))
          return Status(ErrorCode::BadInput, path_ + ": non-finite position at frame " + std::to_string(first + f) +
                                                 ", point " + std::to_string(i / 3));
      }
    }
    return Status();
  }

  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0, data_offset_ = 0;
  uint32_t points_ = 0, frames_ = 0;
  double fps_ = 60.0;
  bool big_endian_ = false;
  std::vector<uint32_t> triangles_;
  std::vector<unsigned char> block_;
};

Status meshTopology(const std::string& mesh_path, uint32_t points, const std::string& cache_path,
                    std::vector<uint32_t>* triangles) {
  ObjMesh mesh;
  PDEANIM_RETURN_IF_ERROR(readObj(mesh_path, &mesh));
  if (mesh.positions.size() / 3 != points)
    return Status(ErrorCode::BadInput, mesh_path + " has " + std::to_string(mesh.positions.size() / 3) +
                                           " vertices, " + cache_path + " has " + std::to_string(points));
  for (uint32_t i : mesh.triangles)
    if (i >= points) return Status(ErrorCode::BadInput, mesh_path + ": a triangle index is out of range");
  *triangles = std::move(mesh.triangles);
  return Status();
}

uint32_t be32(const unsigned char* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }

}  // namespace

Status openPc2Source(const std::string& mesh_path, const std::string& cache_path,
                     const std::function<double(const CacheHeader&)>& rate, std::unique_ptr<FrameSource>* out,
                     CacheHeader* header) {
  auto s = std::make_unique<CacheFileSource>();
  PDEANIM_RETURN_IF_ERROR(s->open(cache_path));
  unsigned char h[kPc2HeaderBytes] = {};
  if (s->size_ >= sizeof h) PDEANIM_RETURN_IF_ERROR(s->readAt(0, sizeof h, h));
  Pc2Header header_fields;
  PDEANIM_RETURN_IF_ERROR(parsePc2Header(cache_path, h, s->size_, &header_fields));
  s->points_ = header_fields.points;
  s->frames_ = header_fields.samples;
  s->data_offset_ = kPc2HeaderBytes;
  CacheHeader fields;
  fields.start_frame = header_fields.start_frame;
  fields.sample_rate = header_fields.sample_rate;
  s->fps_ = rate(fields);
  if (header) *header = fields;
  PDEANIM_RETURN_IF_ERROR(meshTopology(mesh_path, s->points_, cache_path, &s->triangles_));
  *out = std::move(s);
  return Status();
}

Status openMddSource(const std::string& mesh_path, const std::string& mdd_path, double fps,
                     std::unique_ptr<FrameSource>* out) {
  auto s = std::make_unique<CacheFileSource>();
  PDEANIM_RETURN_IF_ERROR(s->open(mdd_path));
  unsigned char h[8];
  if (s->size_ < sizeof h) return Status(ErrorCode::BadInput, mdd_path + ": MDD file shorter than its 8-byte header");
  PDEANIM_RETURN_IF_ERROR(s->readAt(0, sizeof h, h));
  const int32_t frames = static_cast<int32_t>(be32(h)), points = static_cast<int32_t>(be32(h + 4));
  if (frames <= 0 || points <= 0) return Status(ErrorCode::BadInput, mdd_path + ": MDD frame and point counts must be > 0");
  const uint64_t want = 8 + 4ull * frames + 12ull * static_cast<uint64_t>(frames) * static_cast<uint64_t>(points);
  if (want != s->size_)
    return Status(ErrorCode::BadInput, mdd_path + ": MDD header (" + std::to_string(frames) + " frames x " +
                                           std::to_string(points) + " points) needs " + std::to_string(want) +
                                           " bytes, the file has " + std::to_string(s->size_));
  s->points_ = static_cast<uint32_t>(points);
  s->frames_ = static_cast<uint32_t>(frames);
  s->data_offset_ = 8 + 4ull * frames;
  s->big_endian_ = true;
  if (fps > 0) {
    s->fps_ = fps;
  } else {
    std::vector<unsigned char> t(4ull * frames);
    PDEANIM_RETURN_IF_ERROR(s->readAt(8, t.size(), t.data()));
    std::vector<float> times(frames);
    for (int32_t f = 0; f < frames; ++f) times[f] = fromBits(be32(t.data() + 4 * f));
    double rate = 0.0;
    PDEANIM_RETURN_IF_ERROR(mddFrameRate(mdd_path, times, &rate));
    s->fps_ = rate;
  }
  PDEANIM_RETURN_IF_ERROR(meshTopology(mesh_path, s->points_, mdd_path, &s->triangles_));
  *out = std::move(s);
  return Status();
}

namespace {

class ObjSequenceSource : public FrameSource {
 public:
  uint32_t vertexCount() const override { return points_; }
  uint32_t frameCount() const override { return static_cast<uint32_t>(files_.size()); }
  double fps() const override { return fps_; }
  const std::vector<uint32_t>& triangles() const override { return triangles_; }
  Status readFrames(uint32_t first, uint32_t count, float* out) override {
    if (first > files_.size() || count > files_.size() - first)
      return Status(ErrorCode::InvalidArgument, "OBJ sequence: frames out of range");
    for (uint32_t f = 0; f < count; ++f) {
      ObjMesh mesh;
      const std::string& path = files_[first + f];
      PDEANIM_RETURN_IF_ERROR(readObj(path, &mesh));
      if (mesh.positions.size() != 3ull * points_)
        return Status(ErrorCode::BadInput, path + ": " + std::to_string(mesh.positions.size() / 3) + " vertices, " +
                                               files_.front() + " has " + std::to_string(points_) +
                                               " (an OBJ sequence needs one vertex count)");
      if (mesh.triangles != triangles_)
        return Status(ErrorCode::BadInput, path + ": the face list differs from " + files_.front() +
                                               " (an OBJ sequence needs one connectivity)");
      for (float v : mesh.positions)
        if (!std::isfinite(v)) return Status(ErrorCode::BadInput, path + ": a position is not finite");
      std::copy(mesh.positions.begin(), mesh.positions.end(), out + 3ull * points_ * f);
    }
    return Status();
  }

  std::vector<std::string> files_;
  uint32_t points_ = 0;
  double fps_ = 60.0;
  std::vector<uint32_t> triangles_;
};

bool isFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

}  // namespace

Status openObjSequenceSource(const std::string& pattern, double fps, std::unique_ptr<FrameSource>* out,
                             std::vector<std::string>* files) {
  auto s = std::make_unique<ObjSequenceSource>();
  std::string path;
  if (!formatFramePath(pattern, 0, &path))
    return Status(ErrorCode::InvalidArgument, "--obj-sequence needs one frame pattern such as frames/f_%04d.obj");
  uint32_t first = isFile(path) ? 0 : 1;
  for (uint32_t i = first;; ++i) {
    if (!formatFramePath(pattern, i, &path) || !isFile(path)) break;
    if (s->files_.size() >= (1u << 20)) return Status(ErrorCode::LimitExceeded, pattern + ": more than 2^20 frames");
    s->files_.push_back(path);
  }
  if (s->files_.empty())
    return Status(ErrorCode::Io, "OBJ sequence " + pattern + ": neither frame 0 nor frame 1 exists");
  ObjMesh mesh;
  PDEANIM_RETURN_IF_ERROR(readObj(s->files_.front(), &mesh));
  s->points_ = static_cast<uint32_t>(mesh.positions.size() / 3);
  if (s->points_ == 0) return Status(ErrorCode::BadInput, s->files_.front() + ": no vertices");
  for (uint32_t i : mesh.triangles)
    if (i >= s->points_) return Status(ErrorCode::BadInput, s->files_.front() + ": a triangle index is out of range");
  s->triangles_ = std::move(mesh.triangles);
  s->fps_ = fps;
  if (files) *files = s->files_;
  *out = std::move(s);
  return Status();
}

}  // namespace pdeanim::io
