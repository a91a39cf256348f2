// The positions a runtime must give at any t (spec §12): the whole file resolved in an
// Evaluator, and between the source frames of a 2.3 file the blend of §12.13 over it.
// Tests of the lazy, windowed and streaming runtimes compare against this.
#pragma once

#include <cstddef>
#include <cstdint>

#include "format/encoded.h"
#include "format/status.h"
#include "runtime/evaluate.h"
#include "runtime/frame_sampler.h"

namespace pdeanim {

class ReferencePoses {
 public:
  Status init(const Encoded& e, const EvaluatorOptions& options = {}) {
    PDEANIM_RETURN_IF_ERROR(ev_.init(e, options));
    return sampler_.init(&ev_, e.header, e.cuts);
  }
  Status evaluate(double t, float* positions, float* normals = nullptr) const {
    return sampler_.evaluate(t, positions, normals);
  }
  void setTimePolicy(TimePolicy policy) { ev_.setTimePolicy(policy); }
  uint32_t vertexCount() const { return ev_.vertexCount(); }
  double timeStart() const { return ev_.timeStart(); }
  double timeEnd() const { return ev_.timeEnd(); }
  size_t memoryBytes() const { return ev_.memoryBytes(); }
  Evaluator::MemoryBreakdown memoryBreakdown() const { return ev_.memoryBreakdown(); }

 private:
  Evaluator ev_;
  mutable FrameSampler sampler_;  // holds the frames it evaluated: a cache, not a result
};

}  // namespace pdeanim
