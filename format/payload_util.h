// pdeanim format (internal) — what the chunk payload coders (format/chunk_*.cpp) share.
#pragma once

#include <string>

#include "format/bytes.h"
#include "format/status.h"

namespace pdeanim {

inline Status trailing(const ByteReader& r) {
  return Status(ErrorCode::Corrupt, std::to_string(r.remaining()) + " unexpected bytes at the end of the payload");
}

// The reader's own error, else Corrupt if bytes are left over.
inline Status finishReader(const ByteReader& r) {
  if (!r.ok()) return r.status();
  if (!r.atEnd()) return trailing(r);
  return Status();
}

}  // namespace pdeanim
