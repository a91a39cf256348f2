// pdeanim tools — small helpers shared by the text and binary readers in tools/io.
// Internal to tools/io (not part of the public animation_io.h contract).
#pragma once

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "format/status.h"

namespace pdeanim::io {

// Reads a whole file into *data (binary, no newline translation). ErrorCode::Io if the
// file cannot be opened or read. May throw std::bad_alloc; callers catch at their boundary.
Status readWholeFile(const std::string& path, std::string* data);

// "path:line: what" — the one shape of every text-format error message.
Status lineError(const std::string& path, size_t line, const std::string& what);

// Calls fn(line_text, line_number) for every line of text; line_number is 1-based,
// the trailing '\n' and a '\r' before it (CRLF files) are stripped. fn returns a Status;
// the first error stops the walk and is returned.
template <typename Fn>
Status forEachLine(std::string_view text, Fn&& fn) {
  size_t line_number = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++line_number;
    Status status = fn(line, line_number);
    if (!status.ok()) return status;
    pos = end + 1;
  }
  return Status();
}

inline bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits off the next whitespace-separated token of *rest (empty if none left).
inline std::string_view nextToken(std::string_view* rest) {
  size_t i = 0;
  while (i < rest->size() && isBlank((*rest)[i])) ++i;
  size_t j = i;
  while (j < rest->size() && !isBlank((*rest)[j])) ++j;
  std::string_view token = rest->substr(i, j - i);
  rest->remove_prefix(j);
  return token;
}

// The frame rate of an MDD's frame times: uniform within 0.1 % of the interval, increasing
// and at most 10000 fps (one frame: 60), else BadInput naming `path` and --fps.
Status mddFrameRate(const std::string& path, const std::vector<float>& times, double* fps);

// The 32-byte header of a PC2 ("POINTCACHE2\0", version 1, points, startFrame, sampleRate,
// samples), checked against the file's size before anything is allocated: counts > 0,
// finite timing fields, header + points x samples x 12 bytes == file_size. BadInput
// naming `path` otherwise.
struct Pc2Header {
  uint32_t points = 0, samples = 0;
  float start_frame = 0.0f, sample_rate = 1.0f;
};
constexpr uint64_t kPc2HeaderBytes = 32;
Status parsePc2Header(const std::string& path, const unsigned char* header, uint64_t file_size, Pc2Header* out);

// Owns a FILE* so every early return closes it.
class FileCloser {
 public:
  explicit FileCloser(std::FILE* file) : file_(file) {}
  ~FileCloser() {
    if (file_) std::fclose(file_);
  }
  FileCloser(const FileCloser&) = delete;
  FileCloser& operator=(const FileCloser&) = delete;
  std::FILE* get() const { return file_; }
  // Closes now and reports whether buffered writes reached the file.
  bool close() {
    const bool ok = file_ && std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }

 private:
  std::FILE* file_;
};

}  // namespace pdeanim::io
