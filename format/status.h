// pdeanim — the one error type used by format/, codec/ and tools/.
// No exceptions cross format/ or codec/: every fallible function returns a Status.
#pragma once

#include <string>
#include <utility>

namespace pdeanim {

// Stable numeric codes: they are part of the C API (runtime/pdeanim.h) and never renumbered.
enum class ErrorCode : int {
  Ok = 0,
  InvalidArgument = 1,    // a caller passed something that makes no sense
  Io = 2,                 // a file could not be opened, read or written
  Truncated = 3,          // the data ended before a structure did
  BadMagic = 4,           // not a .pdeanim file (or not the expected magic)
  UnsupportedVersion = 5, // a format version this decoder does not read
  ChecksumMismatch = 6,   // a chunk's stored bytes do not match its checksum
  Corrupt = 7,            // structurally invalid data (bad index, bad enum, bad size ...)
  LimitExceeded = 8,      // a count or size above the decoder's limits
  UnknownCriticalChunk = 9, // a critical chunk type this decoder does not know
  ReservedBitSet = 10,    // a reserved bit or field is not zero
  NotAvailable = 11,      // e.g. a time whose segment has not arrived yet in a stream
  BadInput = 12,          // a source animation (OBJ/PC2/glTF) is malformed
  Internal = 13,          // a bug: an invariant did not hold
};

const char* errorCodeName(ErrorCode code);

class Status {
 public:
  Status() = default;
  Status(ErrorCode code, std::string message) : code_(code), message_(std::move(message)) {}
  static Status okStatus() { return Status(); }

  bool ok() const { return code_ == ErrorCode::Ok; }
  ErrorCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "Truncated: chunk 'SEGM' at offset 120: ..." — one line, for CLI output.
  std::string toString() const;

 private:
  ErrorCode code_ = ErrorCode::Ok;
  std::string message_;
};

#define PDEANIM_RETURN_IF_ERROR(expr)      \
  do {                                     \
    ::pdeanim::Status pdeanim_status_ = (expr); \
    if (!pdeanim_status_.ok()) return pdeanim_status_; \
  } while (0)

}  // namespace pdeanim
