// Non-virtual wrappers of the plugin interfaces: input checks, timing, then the virtual.
#include <pilegrasp/algorithms.hpp>
#include <pilegrasp/devices.hpp>

#include <cmath>
#include <string>

namespace pilegrasp {

Cell::~Cell() = default;
Camera::~Camera() = default;
Arm::~Arm() = default;
Gripper::~Gripper() = default;
Segmenter::~Segmenter() = default;
ChangeDetector::~ChangeDetector() = default;
GraspSampler::~GraspSampler() = default;
GraspFilter::~GraspFilter() = default;
ObjectRanker::~ObjectRanker() = default;
RobustnessIndex::~RobustnessIndex() = default;

namespace {
void check_frame(const RgbdFrame& f, const std::string& who) {
  const auto& k = f.intrinsics;
  if (k.width <= 0 || k.height <= 0)
    throw InputError(who + ": frame has no size (width " + std::to_string(k.width) + ", height " +
                     std::to_string(k.height) + ")");
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  if (f.depth.size() != n)
    throw InputError(who + ": depth has " + std::to_string(f.depth.size()) + " pixels, expected " + std::to_string(n));
  if (!f.color.empty() && f.color.size() != 3 * n)
    throw InputError(who + ": colour has " + std::to_string(f.color.size()) + " bytes, expected " + std::to_string(3 * n));
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw InputError(who + ": invalid intrinsics (fx, fy must be > 0)");
  if (!f.camera_to_table.allFinite()) throw InputError(who + ": camera_to_table has non-finite entries");
}
bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }
}  // namespace

Status Cell::reset(std::uint64_t seed) {
  CallTimer t(*this);
  return do_reset(seed);
}

Status Cell::place_single_object(const std::string& object_spec, std::uint64_t) {
  return Status::error(ErrorCode::Internal, instance_name() + ": place_single_object(" + object_spec +
                                                ") is not supported by this cell (simulation only)");
}

Result<ProbeResult> Cell::probe_grasp(const GraspHypothesis&, const ProbeOptions&) {
  return Status::error(ErrorCode::Internal, instance_name() + ": probe_grasp is not supported by this cell (simulation only)");
}

Result<RgbdFrame> Camera::grab(std::chrono::milliseconds deadline) {
  if (deadline.count() <= 0) return Status::error(ErrorCode::InvalidInput, instance_name() + ": deadline must be > 0");
  CallTimer t(*this);
  return do_grab(deadline);
}

Status Arm::move_to(const Pose& target, double speed, double acceleration) {
  // The envelope is checked here, in the framework, so no driver can send an unchecked move.
  Status s = check_motion(envelope_, target, speed, acceleration);
  if (!s.ok()) return Status::error(s.code, instance_name() + ": " + s.message);
  CallTimer t(*this);
  return do_move_to(target, speed, acceleration);
}
Status Arm::stop() {
  CallTimer t(*this);
  return do_stop();
}
Result<ArmState> Arm::state() { return do_state(); }

Status Gripper::activate() {
  CallTimer t(*this);
  return do_activate();
}
Status Gripper::move(double width, double speed, double force) {
  if (!std::isfinite(width) || !std::isfinite(speed) || !std::isfinite(force) || width < 0 || speed <= 0 || force <= 0)
    return Status::error(ErrorCode::InvalidInput, instance_name() + ": gripper move needs finite width >= 0, speed > 0, force > 0");
  CallTimer t(*this);
  return do_move(width, speed, force);
}
Result<GripperStatus> Gripper::status() { return do_status(); }

std::vector<DetectedObject> Segmenter::segment(const RgbdFrame& frame) {
  check_frame(frame, instance_name());
  camera_to_table_used_.reset();
  if (frame.has_camera_to_table) camera_to_table_used_ = frame.camera_to_table;
  CallTimer t(*this);
  return do_segment(frame);
}

ChangeReport ChangeDetector::detect(const RgbdFrame* previous, const std::vector<DetectedObject>& previous_objects,
                                    const RgbdFrame& current, std::vector<DetectedObject>& current_objects) {
  check_frame(current, instance_name());
  if (previous) {
    check_frame(*previous, instance_name() + " (previous frame)");
    if (previous->width() != current.width() || previous->height() != current.height())
      throw InputError(instance_name() + ": previous and current frames differ in size");
  }
  CallTimer t(*this);
  return do_detect(previous, previous_objects, current, current_objects);
}

std::vector<GraspHypothesis> GraspSampler::sample(const Scene& scene, const DetectedObject& object) {
  if (object.polygon_m.size() < 3)
    throw InputError(instance_name() + ": object " + std::to_string(object.id) + " has a degenerate contour (" +
                     std::to_string(object.polygon_m.size()) + " points)");
  for (const auto& p : object.polygon_m)
    if (!p.allFinite()) throw InputError(instance_name() + ": object " + std::to_string(object.id) + " contour has non-finite points");
  CallTimer t(*this);
  return do_sample(scene, object);
}

void GraspFilter::apply(const Scene& scene, std::vector<GraspHypothesis>& hypotheses) {
  CallTimer t(*this);
  do_apply(scene, hypotheses);
}

ObjectRanking ObjectRanker::rank(const Scene& scene, std::vector<GraspHypothesis>& hypotheses) {
  CallTimer t(*this);
  return do_rank(scene, hypotheses);
}

std::string check_wrench_input(const GraspWrenchInput& g) {
  if (g.contacts.size() < 2) return "contacts: need at least 2, got " + std::to_string(g.contacts.size());
  if (!finite3(g.centroid)) return "centroid: not finite";
  if (!std::isfinite(g.mass_kg) || g.mass_kg < 0) return "mass: must be finite and >= 0";
  double rho2 = 0;
  for (std::size_t i = 0; i < g.contacts.size(); ++i) {
    const auto& c = g.contacts[i];
    const std::string field = "contacts[" + std::to_string(i) + "]";
    if (!finite3(c.position)) return field + ".position: not finite";
    if (!finite3(c.normal)) return field + ".normal: not finite";
    if (c.normal.norm() < 1e-9) return field + ".normal: zero length, cannot be normalised";
    rho2 += (c.position - g.centroid).squaredNorm();
  }
  if (rho2 <= 1e-18) return "contacts: all contacts are at the centroid (rho = 0)";
  return {};
}

IndexResult RobustnessIndex::evaluate(const GraspWrenchInput& grasp) {
  const std::string problem = check_wrench_input(grasp);
  if (!problem.empty()) throw InputError(instance_name() + ": " + problem);
  CallTimer t(*this);
  return do_evaluate(grasp);
}

IndexResult RobustnessIndex::evaluate_above(const GraspWrenchInput& grasp, double floor) {
  const std::string problem = check_wrench_input(grasp);
  if (!problem.empty()) throw InputError(instance_name() + ": " + problem);
  CallTimer t(*this);
  return do_evaluate_above(grasp, floor);
}

void RobustnessIndex::begin_search() { do_begin_search(); }

double RobustnessIndex::score_upper_bound(const GraspWrenchInput& grasp) {
  const std::string problem = check_wrench_input(grasp);
  if (!problem.empty()) throw InputError(instance_name() + ": " + problem);
  return do_score_upper_bound(grasp);
}

}  // namespace pilegrasp
