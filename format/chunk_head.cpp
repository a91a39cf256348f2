// pdeanim format — the payload of 'HEAD' (spec §8.1): the file's header fields.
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

// --- 'HEAD' -----------------------------------------------------------------------

void encodeHead(const Header& h, std::vector<uint8_t>* out) {
  putLE32(out, h.flags);
  putLE32(out, h.vertex_count);
  putLE32(out, h.triangle_count);
  putLE32(out, h.curve_count);
  putLE32(out, h.segment_count);
  putLE32(out, h.frame_count);
  putF64(out, h.fps);
  putF64(out, h.t_start);
  putF64(out, h.t_end);
  for (float v : h.bbox_min) putF32(out, v);
  for (float v : h.bbox_max) putF32(out, v);
  putF32(out, h.max_error);
  putF32(out, h.error_bound);
  putU8(out, h.u_bits);
  putU8(out, h.param);
  putLE16(out, 0);  // "Reserved"
}

Status decodeHead(const uint8_t* p, size_t size, Header* h) {
  if (size != kHeadPayloadSize)
    return Status(size < kHeadPayloadSize ? ErrorCode::Truncated : ErrorCode::Corrupt,
                  "payload is " + std::to_string(size) + " bytes, 'HEAD' v1.0 is " + std::to_string(kHeadPayloadSize));
  ByteReader r(p, size);
  r.le32(&h->flags);           // "Header_Flags"
  r.le32(&h->vertex_count);    // "Vertex_Count"
  r.le32(&h->triangle_count);  // "Triangle_Count"
  r.le32(&h->curve_count);     // "Curve_Count"
  r.le32(&h->segment_count);   // "Segment_Count"
  r.le32(&h->frame_count);     // "Frame_Count"
  r.f64(&h->fps);              // "Fps"
  r.f64(&h->t_start);          // "T_Start"
  r.f64(&h->t_end);            // "T_End"
  for (float& v : h->bbox_min) r.f32(&v);  // "Bbox_Min"
  for (float& v : h->bbox_max) r.f32(&v);  // "Bbox_Max"
  r.f32(&h->max_error);        // "Max_Error"
  r.f32(&h->error_bound);      // "Error_Bound"
  r.u8(&h->u_bits);            // "U_Bits"
  r.u8(&h->param);             // "Param"
  uint16_t reserved = 0;
  r.le16(&reserved);           // "Reserved"
  PDEANIM_RETURN_IF_ERROR(finishReader(r));
  if (reserved != 0) return Status(ErrorCode::ReservedBitSet, "reserved field at payload byte 82 is not 0");
  return Status();
}

}  // namespace pdeanim
