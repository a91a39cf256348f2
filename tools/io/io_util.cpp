#include "tools/io/io_util.h"

#include <cerrno>
#include <cmath>
#include <cstring>

namespace pdeanim::io {

Status readWholeFile(const std::string& path, std::string* data) {
  FileCloser file(std::fopen(path.c_str(), "rb"));
  if (!file.get()) return Status(ErrorCode::Io, path + ": cannot open: " + std::strerror(errno));
  data->clear();
  // Chunked reads rather than ftell: works for pipes too, and the final size is exact.
  char buffer[1 << 16];
  for (;;) {
    const size_t got = std::fread(buffer, 1, sizeof(buffer), file.get());
    data->append(buffer, got);
    if (got < sizeof(buffer)) break;
  }
  if (std::ferror(file.get())) return Status(ErrorCode::Io, path + ": read error");
  return Status();
}

Status lineError(const std::string& path, size_t line, const std::string& what) {
  return Status(ErrorCode::BadInput, path + ":" + std::to_string(line) + ": " + what);
}

namespace {

// The rate of uniform times, or 0 if they are not uniform (within 0.1 % of the interval).
double uniformRate(const std::vector<float>& t) {
  if (t.size() < 2) return 60.0;
  const double dt = (static_cast<double>(t.back()) - t.front()) / (t.size() - 1);
  if (!(dt > 0)) return 0.0;
  for (size_t k = 0; k < t.size(); ++k)
    if (!(std::fabs(t[k] - (t.front() + k * dt)) <= 1e-3 * dt + 1e-6 * std::fabs(t[k]))) return 0.0;  // NaN: not uniform
  return 1.0 / dt;
}

}  // namespace

Status mddFrameRate(const std::string& path, const std::vector<float>& times, double* fps) {
  const double rate = uniformRate(times);
  if (!(rate > 0) || !std::isfinite(rate) || rate > 10000)
    return Status(ErrorCode::BadInput, path + ": the MDD frame times are not uniform (or not increasing); "
                                              "give the frame rate with --fps");
  *fps = rate;
  return Status();
}

}  // namespace pdeanim::io
