// pdeanim format — the payload of 'CUTS' (spec §8.14, 2.3): the source frame intervals
// where the animation jumps, which the interpolation between frames does not cross (§12.13).
#include <algorithm>
#include <cstdint>
#include <string>

#include "format/bytes.h"
#include "format/payload_util.h"
#include "format/payloads.h"

namespace pdeanim {

void encodeCuts(const std::vector<uint32_t>& cuts, std::vector<uint8_t>* out) {
  putVarint(out, static_cast<uint32_t>(cuts.size()));  // "Cut_Count"
  uint32_t previous = 0;
  for (size_t i = 0; i < cuts.size(); ++i) {
    putVarint(out, i == 0 ? cuts[i] : cuts[i] - previous);  // "Cut_Deltas"
    previous = cuts[i];
  }
}

Status decodeCuts(const uint8_t* p, size_t size, const Header& h, std::vector<uint32_t>* out) {
  ByteReader r(p, size);
  uint32_t n = 0;
  r.varint(&n);  // "Cut_Count"
  if (!r.ok()) return r.status();
  // A cut lies between frames f and f + 1 < Frame_Count, each interval at most once.
  const uint32_t intervals = h.frame_count > 0 ? h.frame_count - 1 : 0;
  if (n > intervals)
    return Status(ErrorCode::Corrupt, "Cut_Count " + std::to_string(n) + " is not in 0.." + std::to_string(intervals) +
                                          " (the frame intervals of " + std::to_string(h.frame_count) + " frames)");
  if (!r.need(n, "Cut_Deltas")) return r.status();
  out->assign(n, 0);
  uint64_t f = 0;
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t d = 0;
    if (!r.varint(&d)) return r.status();  // "Cut_Deltas"
    f += d;
    // A running sum past 2^32 can only be a cut after the last frame (validateCuts).
    (*out)[i] = static_cast<uint32_t>(std::min<uint64_t>(f, UINT32_MAX));
  }
  return finishReader(r);
}

}  // namespace pdeanim
