// pdeanim tools — source animations read a few frames at a time (codec/frame_source.h):
// what the streaming encoder and the range encoder read, so that memory does not grow
// with the frame count. Each checks its file's header and size when it is opened, reads
// frames on request, and reports a non-finite position as BadInput naming frame and point.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "codec/frame_source.h"
#include "tools/io/animation_io.h"

namespace pdeanim::io {

// Header fields of an opened point cache (PC2: startFrame, sampleRate; MDD: times).
struct CacheHeader {
  float start_frame = 0.0f, sample_rate = 1.0f;  // PC2
  std::vector<float> times;                      // MDD
};

// mesh.obj (topology) + anim.pc2. The vertex counts must match. The frame rate is
// rate(the PC2's header), so a caller can derive it from the sampleRate field.
Status openPc2Source(const std::string& mesh_path, const std::string& cache_path,
                     const std::function<double(const CacheHeader&)>& rate, std::unique_ptr<FrameSource>* out,
                     CacheHeader* header = nullptr);
// mesh.obj + cache.mdd; fps: as given if > 0, else from the MDD's times (uniform, as
// loadMddAnimation requires).
Status openMddSource(const std::string& mesh_path, const std::string& mdd_path, double fps,
                     std::unique_ptr<FrameSource>* out);
// One OBJ per frame (pattern as for loadObjSequence): every frame file must have the
// first one's vertex count and face list when it is read. *files gets the frame files.
Status openObjSequenceSource(const std::string& pattern, double fps, std::unique_ptr<FrameSource>* out,
                             std::vector<std::string>* files = nullptr);

}  // namespace pdeanim::io
