// pdeanim format — the payload of 'SEEK' (spec §8.9): the seek table.
#include "format/payloads.h"

#include <algorithm>
#include <string>

#include "format/bytes.h"
#include "format/chunks.h"
#include "format/motion_coding.h"
#include "format/payload_util.h"
#include "format/q_coding.h"
#include "format/validate.h"

namespace pdeanim {

// --- 'SEEK' -----------------------------------------------------------------------

void encodeSeek(const std::vector<SeekEntry>& entries, std::vector<uint8_t>* out) {
  putLE32(out, static_cast<uint32_t>(entries.size()));
  for (const SeekEntry& e : entries) {
    putF64(out, e.t0);
    putF64(out, e.t1);
    putLE64(out, e.offset);
    putLE32(out, e.size);
  }
}

Status decodeSeek(const uint8_t* p, size_t size, const Header& h, std::vector<SeekEntry>* out) {
  ByteReader r(p, size);
  uint32_t n = 0;
  r.le32(&n);  // "Entry_Count"
  if (!r.ok()) return r.status();
  if (n != h.segment_count)
    return Status(ErrorCode::Corrupt, "seek table has " + std::to_string(n) + " entries, segment_count is " +
                                          std::to_string(h.segment_count));
  if (size != 4 + uint64_t(n) * kSeekEntrySize)
    return Status(size < 4 + uint64_t(n) * kSeekEntrySize ? ErrorCode::Truncated : ErrorCode::Corrupt,
                  "payload is " + std::to_string(size) + " bytes, " + std::to_string(n) + " entries need " +
                      std::to_string(4 + uint64_t(n) * kSeekEntrySize));
  out->assign(n, SeekEntry());
  for (SeekEntry& e : *out) {
    r.f64(&e.t0);      // "Seek_T0"
    r.f64(&e.t1);      // "Seek_T1"
    r.le64(&e.offset); // "Seek_Offset"
    r.le32(&e.size);   // "Seek_Size"
  }
  return finishReader(r);
}

}  // namespace pdeanim
