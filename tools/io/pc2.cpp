// PC2 point caches (Blender / 3ds Max). Layout, little-endian (field names as in the
// Blender exporter):
//   char[12] signature "POINTCACHE2\0" | int32 fileVersion = 1 | int32 numPoints |
//   float32 startFrame | float32 sampleRate | int32 numSamples |
//   numSamples x numPoints x {float32 x, y, z}   (sample-major)
// Every value is decoded byte by byte, so the reader is correct on any host byte order.
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "tools/io/animation_io.h"
#include "tools/io/io_util.h"

namespace pdeanim::io {
namespace {

constexpr char kPc2Magic[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
constexpr int32_t kPc2Version = 1;
constexpr uint64_t kPc2BytesPerPoint = 12;  // 3 x float32

uint32_t readLE32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}
int32_t readLEInt32(const unsigned char* p) { return static_cast<int32_t>(readLE32(p)); }
float readLEFloat(const unsigned char* p) {
  const uint32_t bits = readLE32(p);
  float value;
  std::memcpy(&value, &bits, sizeof(value));  // a bit cast of one scalar, not a struct
  return value;
}

void writeLE32(unsigned char* p, uint32_t v) {
  p[0] = static_cast<unsigned char>(v);
  p[1] = static_cast<unsigned char>(v >> 8);
  p[2] = static_cast<unsigned char>(v >> 16);
  p[3] = static_cast<unsigned char>(v >> 24);
}
void writeLEFloat(unsigned char* p, float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  writeLE32(p, bits);
}

Status bad(const std::string& path, const std::string& what) {
  return Status(ErrorCode::BadInput, path + ": " + what);
}

// File size without reading it, so the header can be checked before any allocation.
bool fileSize(std::FILE* file, uint64_t* size) {
  if (fseeko(file, 0, SEEK_END) != 0) return false;
  const off_t end = ftello(file);
  if (end < 0 || fseeko(file, 0, SEEK_SET) != 0) return false;
  *size = static_cast<uint64_t>(end);
  return true;
}

Status readPc2Impl(const std::string& path, PointCache* cache) {
  FileCloser file(std::fopen(path.c_str(), "rb"));
  if (!file.get()) return Status(ErrorCode::Io, path + ": cannot open: " + std::strerror(errno));
  uint64_t actual_size = 0;
  if (!fileSize(file.get(), &actual_size)) return Status(ErrorCode::Io, path + ": cannot determine file size");
  unsigned char header[kPc2HeaderBytes] = {};
  if (actual_size >= kPc2HeaderBytes && std::fread(header, 1, sizeof(header), file.get()) != sizeof(header))
    return Status(ErrorCode::Io, path + ": read error in header");
  Pc2Header h;
  PDEANIM_RETURN_IF_ERROR(parsePc2Header(path, header, actual_size, &h));
  const uint64_t bytes_per_sample = static_cast<uint64_t>(h.points) * kPc2BytesPerPoint;
  const uint64_t float_count = bytes_per_sample / 4 * static_cast<uint64_t>(h.samples);
  if (float_count > SIZE_MAX / sizeof(float)) return Status(ErrorCode::LimitExceeded, path + ": too large");

  PointCache result;
  result.point_count = h.points;
  result.sample_count = h.samples;
  result.start_frame = h.start_frame;
  result.sample_rate = h.sample_rate;
  result.positions.resize(static_cast<size_t>(float_count));

  // Decoded in blocks so the byte buffer stays small next to the float array.
  constexpr size_t kBlockFloats = size_t{1} << 16;
  std::vector<unsigned char> block(kBlockFloats * 4);
  size_t done = 0;
  while (done < result.positions.size()) {
    const size_t n = std::min(kBlockFloats, result.positions.size() - done);
    if (std::fread(block.data(), 1, n * 4, file.get()) != n * 4)
      return Status(ErrorCode::Io, path + ": read error at byte " + std::to_string(kPc2HeaderBytes + done * 4));
    for (size_t i = 0; i < n; ++i) {
      const float value = readLEFloat(block.data() + 4 * i);
      if (!std::isfinite(value)) {
        const size_t point = (done + i) / 3;
        return bad(path, "non-finite position at sample " + std::to_string(point / result.point_count) +
                             ", point " + std::to_string(point % result.point_count));
      }
      result.positions[done + i] = value;
    }
    done += n;
  }
  *cache = std::move(result);
  return Status();
}

}  // namespace

Status parsePc2Header(const std::string& path, const unsigned char* header, uint64_t file_size, Pc2Header* out) {
  auto bad = [&](const std::string& what) { return Status(ErrorCode::BadInput, path + ": " + what); };
  if (file_size < kPc2HeaderBytes)
    return bad("truncated PC2 header: file is " + std::to_string(file_size) + " bytes, header needs " +
               std::to_string(kPc2HeaderBytes));
  if (std::memcmp(header, kPc2Magic, sizeof(kPc2Magic)) != 0) return bad("not a PC2 file (signature is not \"POINTCACHE2\\0\")");
  const int32_t version = readLEInt32(header + 12);
  const int32_t num_points = readLEInt32(header + 16);
  const float start_frame = readLEFloat(header + 20);
  const float sample_rate = readLEFloat(header + 24);
  const int32_t num_samples = readLEInt32(header + 28);
  if (version != kPc2Version) return bad("unsupported PC2 fileVersion " + std::to_string(version) + " (only 1 is read)");
  if (num_points <= 0) return bad("PC2 numPoints is " + std::to_string(num_points) + " (must be > 0)");
  if (num_samples <= 0) return bad("PC2 numSamples is " + std::to_string(num_samples) + " (must be > 0)");
  if (!std::isfinite(start_frame) || !std::isfinite(sample_rate)) return bad("PC2 startFrame/sampleRate is not finite");
  // points * 12 < 2^35 and samples < 2^31, so the product fits in 64 bits.
  const uint64_t bytes_per_sample = static_cast<uint64_t>(num_points) * kPc2BytesPerPoint;
  const uint64_t expected_size = kPc2HeaderBytes + bytes_per_sample * static_cast<uint64_t>(num_samples);
  if (file_size != expected_size)
    return bad(std::string(file_size < expected_size ? "truncated PC2" : "PC2 has trailing bytes") +
               ": header declares " + std::to_string(num_points) + " points x " + std::to_string(num_samples) +
               " samples = " + std::to_string(expected_size) + " bytes, file is " + std::to_string(file_size) +
               " bytes");
  out->points = static_cast<uint32_t>(num_points);
  out->samples = static_cast<uint32_t>(num_samples);
  out->start_frame = start_frame;
  out->sample_rate = sample_rate;
  return Status();
}


Status readPc2(const std::string& path, PointCache* cache) {
  try {
    return readPc2Impl(path, cache);
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, path + ": out of memory");
  } catch (const std::exception& e) {
    return Status(ErrorCode::Internal, path + ": " + e.what());
  }
}

Status writePc2(const std::string& path, const PointCache& cache) {
  if (cache.point_count == 0 || cache.sample_count == 0)
    return Status(ErrorCode::InvalidArgument, path + ": PC2 needs at least one point and one sample");
  if (cache.point_count > INT32_MAX || cache.sample_count > INT32_MAX)
    return Status(ErrorCode::InvalidArgument, path + ": PC2 counts must fit in int32");
  const uint64_t float_count = static_cast<uint64_t>(cache.point_count) * cache.sample_count * 3;
  if (cache.positions.size() != float_count)
    return Status(ErrorCode::InvalidArgument, path + ": positions hold " + std::to_string(cache.positions.size()) +
                                                  " floats, expected samples*points*3 = " +
                                                  std::to_string(float_count));
  try {
    FileCloser file(std::fopen(path.c_str(), "wb"));
    if (!file.get()) return Status(ErrorCode::Io, path + ": cannot open for writing: " + std::strerror(errno));
    unsigned char header[kPc2HeaderBytes];
    std::memcpy(header, kPc2Magic, sizeof(kPc2Magic));
    writeLE32(header + 12, static_cast<uint32_t>(kPc2Version));
    writeLE32(header + 16, cache.point_count);
    writeLEFloat(header + 20, cache.start_frame);
    writeLEFloat(header + 24, cache.sample_rate);
    writeLE32(header + 28, cache.sample_count);
    bool ok = std::fwrite(header, 1, sizeof(header), file.get()) == sizeof(header);
    constexpr size_t kBlockFloats = size_t{1} << 16;
    std::vector<unsigned char> block(kBlockFloats * 4);
    for (size_t done = 0; ok && done < cache.positions.size();) {
      const size_t n = std::min(kBlockFloats, cache.positions.size() - done);
      for (size_t i = 0; i < n; ++i) writeLEFloat(block.data() + 4 * i, cache.positions[done + i]);
      ok = std::fwrite(block.data(), 1, n * 4, file.get()) == n * 4;
      done += n;
    }
    errno = 0;
    const bool closed = file.close();
    if (!closed || !ok) return Status(ErrorCode::Io, path + ": write failed: " + std::strerror(errno != 0 ? errno : EIO));
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, path + ": out of memory");
  }
}

Pc2Writer::~Pc2Writer() {
  if (file_) std::fclose(file_);
}

Status Pc2Writer::open(const std::string& path, uint32_t point_count, uint32_t sample_count, float start_frame,
                       float sample_rate) {
  if (file_) return Status(ErrorCode::Internal, path + ": Pc2Writer already open");
  if (point_count == 0 || sample_count == 0)
    return Status(ErrorCode::InvalidArgument, path + ": PC2 needs at least one point and one sample");
  if (point_count > INT32_MAX || sample_count > INT32_MAX)
    return Status(ErrorCode::InvalidArgument, path + ": PC2 counts must fit in int32");
  path_ = path;
  points_ = point_count;
  samples_ = sample_count;
  written_ = 0;
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) return Status(ErrorCode::Io, path + ": cannot open for writing: " + std::strerror(errno));
  unsigned char header[kPc2HeaderBytes];
  std::memcpy(header, kPc2Magic, sizeof(kPc2Magic));
  writeLE32(header + 12, static_cast<uint32_t>(kPc2Version));
  writeLE32(header + 16, point_count);
  writeLEFloat(header + 20, start_frame);
  writeLEFloat(header + 24, sample_rate);
  writeLE32(header + 28, sample_count);
  if (std::fwrite(header, 1, sizeof(header), file_) != sizeof(header))
    return Status(ErrorCode::Io, path + ": write failed: " + std::strerror(errno));
  block_.resize(static_cast<size_t>(point_count) * kPc2BytesPerPoint);
  return Status();
}

Status Pc2Writer::writeSample(const float* positions) {
  if (!file_) return Status(ErrorCode::Internal, path_ + ": Pc2Writer not open");
  if (written_ >= samples_) return Status(ErrorCode::Internal, path_ + ": more samples than the PC2 header declares");
  const size_t floats = static_cast<size_t>(points_) * 3;
  for (size_t i = 0; i < floats; ++i) writeLEFloat(block_.data() + 4 * i, positions[i]);
  if (std::fwrite(block_.data(), 1, block_.size(), file_) != block_.size())
    return Status(ErrorCode::Io, path_ + ": write failed: " + std::strerror(errno));
  ++written_;
  return Status();
}

Status Pc2Writer::close() {
  if (!file_) return Status(ErrorCode::Internal, path_ + ": Pc2Writer not open");
  std::FILE* f = file_;
  file_ = nullptr;
  if (written_ != samples_) {
    std::fclose(f);
    return Status(ErrorCode::Internal, path_ + ": " + std::to_string(written_) + " of " + std::to_string(samples_) +
                                           " samples written");
  }
  errno = 0;
  const bool flushed = std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  const int err = errno;
  if (std::fclose(f) != 0 || !flushed)
    return Status(ErrorCode::Io, path_ + ": write failed: " + std::strerror(err != 0 ? err : EIO));
  return Status();
}

}  // namespace pdeanim::io
