// The Evaluator's public face: every call goes to its EvaluatorCore (evaluate_internal.h).
#include "runtime/evaluate.h"

#include "runtime/evaluate_internal.h"

namespace pdeanim {

Evaluator::Evaluator() : core_(new EvaluatorCore()) {}
Evaluator::~Evaluator() = default;
Evaluator::Evaluator(Evaluator&&) noexcept = default;
Evaluator& Evaluator::operator=(Evaluator&&) noexcept = default;

Status Evaluator::initStatic(const Encoded& static_part, const EvaluatorOptions& options) {
  return core_->initStatic(static_part, options);
}
Status Evaluator::init(const Encoded& encoded, const EvaluatorOptions& options) { return core_->init(encoded, options); }
Status Evaluator::addSegment(const Segment& segment) { return core_->addSegment(segment); }
Status Evaluator::setSegment(uint32_t index, const Segment& segment, const Segment* previous) {
  return core_->setSegment(index, segment, previous);
}
uint32_t Evaluator::vertexCount() const { return core_->vertexCount(); }
uint32_t Evaluator::segmentCount() const { return core_->segmentCount(); }
double Evaluator::timeStart() const { return core_->timeStart(); }
double Evaluator::timeEnd() const { return core_->timeEnd(); }
double Evaluator::policyTime(double t) const { return core_->policyTime(t); }
int Evaluator::segmentForTime(double t) const { return core_->segmentForTime(t); }
Status Evaluator::evaluate(double t, float* positions, float* normals) const {
  return core_->evaluate(t, positions, normals);
}
Status Evaluator::normalsOf(const float* positions, float* normals) const { return core_->normalsOf(positions, normals); }
Status Evaluator::evaluateSegment(uint32_t segment, double tau, float* positions) const {
  return core_->evaluateSegment(segment, tau, positions);
}
void Evaluator::setTimePolicy(TimePolicy policy) { core_->setTimePolicy(policy); }
size_t Evaluator::triangleIndexCount() const { return core_->triangleIndexCount(); }
void Evaluator::copyTriangles(uint32_t* out) const { core_->copyTriangles(out); }
size_t Evaluator::memoryBytes() const { return core_->memoryBytes(); }
Evaluator::MemoryBreakdown Evaluator::memoryBreakdown() const { return core_->memoryBreakdown(); }

}  // namespace pdeanim
