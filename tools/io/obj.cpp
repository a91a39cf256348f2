// OBJ reading and writing. Only `v` and `f` lines matter to pdeanim; everything else
// (vn, vt, o, g, s, usemtl, mtllib, comments ...) is skipped. The whole file is read
// at once and parsed with std::from_chars: iostream per-token parsing is ~10x slower
// on the 500k-line meshes we care about.
#include <cerrno>
#include <charconv>
#include <cstring>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "tools/io/animation_io.h"
#include "tools/io/io_util.h"

namespace pdeanim::io {
namespace {

// Parses a whole token as a float32. from_chars rejects a leading '+', which some
// exporters write, so it is skipped here. Returns false for anything that is not
// entirely a number; non-finite values are reported separately by the caller.
bool parseFloatToken(std::string_view token, float* value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* first = token.data();
  const char* last = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(first, last, *value);
  if (ptr != last) return false;
  if (ec == std::errc::result_out_of_range) {
    // Overflow or float32 underflow. Underflow (a denormal or tiny value) is a valid
    // coordinate; decide through double so only true overflow becomes an error.
    double wide = 0.0;
    auto [wptr, wec] = std::from_chars(first, last, wide);
    if (wptr != last || wec != std::errc()) return false;
    *value = static_cast<float>(wide);  // inf on overflow: caught by the finite check
    return true;
  }
  return ec == std::errc();
}

// A reference to a vertex, checked once the whole file is known: OBJ allows a positive
// index to name a vertex defined later in the file.
struct PendingIndex {
  size_t triangle_slot;  // position in ObjMesh::triangles
  size_t line;
  int64_t index;  // 1-based as written
};

class ObjParser {
 public:
  ObjParser(const std::string& path, ObjMesh* mesh) : path_(path), mesh_(mesh) {}

  Status parseLine(std::string_view line, size_t line_number) {
    std::string_view rest = line;
    const std::string_view keyword = nextToken(&rest);
    if (keyword == "v") return parseVertex(rest, line_number);
    if (keyword == "f") return parseFace(rest, line_number);
    return Status();  // vn, vt, o, g, s, usemtl, mtllib, '#', blank lines ...
  }

  Status finish() {
    const size_t vertex_count = mesh_->positions.size() / 3;
    if (vertex_count == 0) return Status(ErrorCode::BadInput, path_ + ": no vertices ('v' lines)");
    if (vertex_count > UINT32_MAX) return Status(ErrorCode::BadInput, path_ + ": more than 2^32-1 vertices");
    for (const PendingIndex& p : pending_) {
      if (static_cast<uint64_t>(p.index) > vertex_count) return outOfRange(p.line, p.index, vertex_count);
      mesh_->triangles[p.triangle_slot] = static_cast<uint32_t>(p.index - 1);
    }
    return Status();
  }

 private:
  Status parseVertex(std::string_view rest, size_t line_number) {
    float xyz[3];
    for (int axis = 0; axis < 3; ++axis) {
      const std::string_view token = nextToken(&rest);
      if (token.empty()) return lineError(path_, line_number, "vertex needs 3 coordinates");
      if (!parseFloatToken(token, &xyz[axis]))
        return lineError(path_, line_number, "cannot parse coordinate '" + std::string(token) + "'");
      if (!std::isfinite(xyz[axis]))
        return lineError(path_, line_number, "non-finite coordinate '" + std::string(token) + "'");
    }
    // Any further values (w, or the r g b of vertex-colour OBJ) are ignored.
    mesh_->positions.insert(mesh_->positions.end(), xyz, xyz + 3);
    return Status();
  }

  // One face corner: `v`, `v/vt`, `v//vn` or `v/vt/vn`; only v is used, but the other
  // fields must still be integers so a garbled line is not silently accepted.
  Status parseCorner(std::string_view token, size_t line_number, int64_t* index) {
    const char* p = token.data();
    const char* end = token.data() + token.size();
    auto [ptr, ec] = std::from_chars(p, end, *index);
    if (ec != std::errc() || (ptr != end && *ptr != '/'))
      return lineError(path_, line_number, "cannot parse face index '" + std::string(token) + "'");
    for (int field = 0; field < 2 && ptr != end; ++field) {
      ++ptr;  // the '/'
      if (ptr == end) break;
      if (*ptr == '/') continue;  // empty vt in `v//vn`
      int64_t ignored = 0;
      auto [next, fec] = std::from_chars(ptr, end, ignored);
      if (fec != std::errc() || (next != end && *next != '/'))
        return lineError(path_, line_number, "cannot parse face index '" + std::string(token) + "'");
      ptr = next;
    }
    if (ptr != end) return lineError(path_, line_number, "cannot parse face index '" + std::string(token) + "'");
    if (*index == 0) return lineError(path_, line_number, "face index 0 (OBJ indices start at 1)");
    return Status();
  }

  Status parseFace(std::string_view rest, size_t line_number) {
    corners_.clear();
    const size_t defined = mesh_->positions.size() / 3;  // vertices seen so far
    for (;;) {
      const std::string_view token = nextToken(&rest);
      if (token.empty() || token[0] == '#') break;  // trailing comment
      int64_t index = 0;
      PDEANIM_RETURN_IF_ERROR(parseCorner(token, line_number, &index));
      if (index < 0) {
        // Relative: -1 is the most recently defined vertex.
        if (index < -static_cast<int64_t>(defined)) return outOfRange(line_number, index, defined);
        index = static_cast<int64_t>(defined) + index + 1;
      }
      corners_.push_back(index);
    }
    if (corners_.size() < 3)
      return lineError(path_, line_number,
                       "face has " + std::to_string(corners_.size()) + " indices (needs at least 3)");
    // Fan around the first corner: (0, i, i+1). Exact for convex polygons, which is
    // what exporters write for quads.
    for (size_t i = 1; i + 1 < corners_.size(); ++i) {
      addCorner(corners_[0], defined, line_number);
      addCorner(corners_[i], defined, line_number);
      addCorner(corners_[i + 1], defined, line_number);
    }
    return Status();
  }

  void addCorner(int64_t index, size_t defined, size_t line_number) {
    if (static_cast<uint64_t>(index) > defined)
      pending_.push_back({mesh_->triangles.size(), line_number, index});
    mesh_->triangles.push_back(static_cast<uint32_t>(index - 1));  // fixed up in finish()
  }

  Status outOfRange(size_t line, int64_t index, size_t vertex_count) const {
    return lineError(path_, line,
                     "face index " + std::to_string(index) + " out of range (" + std::to_string(vertex_count) +
                         " vertices)");
  }

  const std::string& path_;
  ObjMesh* mesh_;
  std::vector<int64_t> corners_;  // reused per face
  std::vector<PendingIndex> pending_;
};

void appendFormat(std::string* out, const char* format, double a, double b, double c) {
  char buffer[128];
  const int n = std::snprintf(buffer, sizeof(buffer), format, a, b, c);
  if (n > 0) out->append(buffer, static_cast<size_t>(n));
}

}  // namespace

Status readObj(const std::string& path, ObjMesh* mesh) {
  try {
    ObjMesh result;
    std::string text;
    PDEANIM_RETURN_IF_ERROR(readWholeFile(path, &text));
    // A rough reservation (about 30 bytes per line) avoids most regrowth.
    result.positions.reserve(text.size() / 30);
    result.triangles.reserve(text.size() / 15);
    ObjParser parser(path, &result);
    std::string_view body = text;
    // A UTF-8 byte-order mark (some Windows exporters write one) is not part of the
    // first line: left in, it would turn "v ..." into an unknown keyword and drop the
    // first vertex without a word.
    if (body.size() >= 3 && body.compare(0, 3, "\xEF\xBB\xBF") == 0) body.remove_prefix(3);
    PDEANIM_RETURN_IF_ERROR(forEachLine(body, [&](std::string_view line, size_t line_number) {
      return parser.parseLine(line, line_number);
    }));
    PDEANIM_RETURN_IF_ERROR(parser.finish());
    result.positions.shrink_to_fit();
    result.triangles.shrink_to_fit();
    *mesh = std::move(result);
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, path + ": out of memory");
  } catch (const std::exception& e) {
    return Status(ErrorCode::Internal, path + ": " + e.what());
  }
}

Status writeObj(const std::string& path, const float* positions, uint32_t vertex_count,
                const std::vector<uint32_t>& triangles) {
  if (vertex_count > 0 && !positions) return Status(ErrorCode::InvalidArgument, path + ": positions is null");
  if (triangles.size() % 3 != 0)
    return Status(ErrorCode::InvalidArgument, path + ": triangle index count is not a multiple of 3");
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i] >= vertex_count)
      return Status(ErrorCode::InvalidArgument, path + ": triangle " + std::to_string(i / 3) +
                                                    " references vertex " + std::to_string(triangles[i]) +
                                                    " of " + std::to_string(vertex_count));
  try {
    FileCloser file(std::fopen(path.c_str(), "wb"));
    if (!file.get()) return Status(ErrorCode::Io, path + ": cannot open for writing: " + std::strerror(errno));
    // Formatted in a memory buffer, flushed in large blocks.
    std::string out;
    out.reserve(1 << 20);
    bool write_ok = true;
    auto flush = [&](bool force) {
      if (out.size() >= (1u << 20) || (force && !out.empty())) {
        write_ok = write_ok && std::fwrite(out.data(), 1, out.size(), file.get()) == out.size();
        out.clear();
      }
    };
    for (uint32_t v = 0; v < vertex_count; ++v) {
      // %.9g: 9 significant digits round-trip every float32 exactly.
      appendFormat(&out, "v %.9g %.9g %.9g\n", positions[3 * size_t{v}], positions[3 * size_t{v} + 1],
                   positions[3 * size_t{v} + 2]);
      flush(false);
    }
    char buffer[64];
    for (size_t t = 0; t < triangles.size(); t += 3) {
      const int n = std::snprintf(buffer, sizeof(buffer), "f %" PRIu32 " %" PRIu32 " %" PRIu32 "\n",
                                  triangles[t] + 1, triangles[t + 1] + 1, triangles[t + 2] + 1);
      out.append(buffer, static_cast<size_t>(n));
      flush(false);
    }
    flush(true);
    errno = 0;
    const bool closed = file.close();
    if (!closed || !write_ok)
      return Status(ErrorCode::Io, path + ": write failed: " + std::strerror(errno != 0 ? errno : EIO));
    return Status();
  } catch (const std::bad_alloc&) {
    return Status(ErrorCode::LimitExceeded, path + ": out of memory");
  }
}

}  // namespace pdeanim::io
