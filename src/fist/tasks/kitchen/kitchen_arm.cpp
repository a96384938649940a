#include "fist/tasks/kitchen/kitchen_arm.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

namespace {

constexpr int kJ = KitchenArm::kArmJoints;
constexpr double kOrientationWeight = 0.4;  // metres per radian: how much an orientation error counts
constexpr double kDamping = 0.05;            // DLS damping (lambda), keeps steps bounded near singularities
constexpr double kPostureGain = 0.1;         // null-space pull toward the reset posture per iteration
constexpr double kMaxStep = 0.05;            // metres of position error corrected per iteration
constexpr double kLimitMargin = 0.03;        // radians kept from each joint limit

}  // namespace

std::array<double, 4> quaternion_multiply(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  std::array<double, 4> r{};
  mju_mulQuat(r.data(), a.data(), b.data());
  return r;
}

std::array<double, 4> axis_angle_quaternion(double x, double y, double z, double angle) {
  std::array<double, 4> r{};
  const double axis[3] = {x, y, z};
  mju_axisAngle2Quat(r.data(), axis, angle);
  return r;
}

double orientation_distance(const std::array<double, 4>& a, const std::array<double, 4>& b) {
  double d[3];
  mju_subQuat(d, a.data(), b.data());
  return mju_norm3(d);
}

KitchenArm::KitchenArm(std::shared_ptr<const KitchenModel> model) : model_(std::move(model)) {
  if (!model_) throw Error("KitchenArm: no model");
  scratch_ = mj_makeData(model_->model());
  if (!scratch_) throw Error("MuJoCo: cannot allocate scratch data for the Kitchen arm");
  std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.end(), scratch_->qpos);
  std::copy(Kitchen::kInitQpos.begin(), Kitchen::kInitQpos.begin() + kJ, rest_.begin());
}

KitchenArm::~KitchenArm() {
  if (scratch_) mj_deleteData(scratch_);
}

void KitchenArm::set_posture(const double* q) { std::copy(q, q + kJ, rest_.begin()); }

GripperPose KitchenArm::forward(const double* q, double finger) {
  const mjModel* m = model_->model();
  std::copy(q, q + kJ, scratch_->qpos);
  scratch_->qpos[7] = scratch_->qpos[8] = finger;
  mj_kinematics(m, scratch_);
  const int site = model_->end_effector_site();
  GripperPose pose;
  std::copy(scratch_->site_xpos + 3 * site, scratch_->site_xpos + 3 * site + 3, pose.position.begin());
  mju_mat2Quat(pose.orientation.data(), scratch_->site_xmat + 9 * site);
  pose.finger = finger;
  return pose;
}

double KitchenArm::solve(const double* q_start, const GripperPose& target, double* q_out, int iterations) {
  const mjModel* m = model_->model();
  const int nv = m->nv;
  const int site = model_->end_effector_site();
  double q[kJ];
  std::copy(q_start, q_start + kJ, q);
  std::copy(q, q + kJ, scratch_->qpos);
  scratch_->qpos[7] = scratch_->qpos[8] = target.finger;

  double jacp[3 * KitchenModel::kQvel], jacr[3 * KitchenModel::kQvel];
  double J[6 * kJ], A[36], AinvJ[6 * kJ], e[6], y[6], dq[kJ], column[6];
  double position_error = 0.0;
  for (int it = 0; it <= iterations; ++it) {
    mj_kinematics(m, scratch_);
    mj_comPos(m, scratch_);
    const double* p = scratch_->site_xpos + 3 * site;
    double current[4], rotation[3];
    mju_mat2Quat(current, scratch_->site_xmat + 9 * site);
    for (int k = 0; k < 3; ++k) e[k] = target.position[static_cast<size_t>(k)] - p[k];
    position_error = mju_norm3(e);
    if (it == iterations) break;
    const double scale = position_error > kMaxStep ? kMaxStep / position_error : 1.0;
    for (int k = 0; k < 3; ++k) e[k] *= scale;
    // target = current * quat(rotation), rotation in the site's frame; the Jacobian is in world axes.
    mju_subQuat(rotation, target.orientation.data(), current);
    mju_rotVecMat(e + 3, rotation, scratch_->site_xmat + 9 * site);
    for (int k = 3; k < 6; ++k) e[k] *= kOrientationWeight;

    mj_jacSite(m, scratch_, jacp, jacr, site);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < kJ; ++c) {
        J[r * kJ + c] = jacp[r * nv + c];
        J[(r + 3) * kJ + c] = kOrientationWeight * jacr[r * nv + c];
      }
    // A = J J' + lambda^2 I, factored once; dq = J' A^-1 e, plus the posture pull projected onto
    // the null space (I - J' A^-1 J).
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 6; ++c) {
        double s = r == c ? kDamping * kDamping : 0.0;
        for (int k = 0; k < kJ; ++k) s += J[r * kJ + k] * J[c * kJ + k];
        A[r * 6 + c] = s;
      }
    mju_cholFactor(A, 6, 1e-12);
    mju_cholSolve(y, A, e, 6);
    for (int c = 0; c < kJ; ++c) {
      for (int r = 0; r < 6; ++r) column[r] = J[r * kJ + c];
      double solved[6];
      mju_cholSolve(solved, A, column, 6);
      for (int r = 0; r < 6; ++r) AinvJ[r * kJ + c] = solved[r];
    }
    double pull[kJ];
    for (int c = 0; c < kJ; ++c) pull[c] = kPostureGain * (rest_[static_cast<size_t>(c)] - q[c]);
    for (int c = 0; c < kJ; ++c) {
      double s = 0.0;
      for (int r = 0; r < 6; ++r) s += J[r * kJ + c] * y[r];
      // (I - J' A^-1 J) pull, row c
      double projected = pull[c];
      for (int k = 0; k < kJ; ++k) {
        double jk = 0.0;
        for (int r = 0; r < 6; ++r) jk += J[r * kJ + c] * AinvJ[r * kJ + k];
        projected -= jk * pull[k];
      }
      dq[c] = s + projected;
    }
    for (int c = 0; c < kJ; ++c) {
      const int joint = c;  // arm joints are the model's first seven, qpos 0..6
      const double low = m->jnt_range[2 * joint] + kLimitMargin, high = m->jnt_range[2 * joint + 1] - kLimitMargin;
      q[c] = std::clamp(q[c] + dq[c], low, high);
      scratch_->qpos[c] = q[c];
    }
  }
  std::copy(q, q + kJ, q_out);
  return position_error;
}

void KitchenArm::action(const Kitchen& env, const double* q_des, double finger, double* action_out) {
  const mjModel* m = model_->model();
  // Gravity (and the arm's own bias forces) at the desired posture, at rest.
  std::copy(q_des, q_des + kJ, scratch_->qpos);
  scratch_->qpos[7] = scratch_->qpos[8] = finger;
  std::fill(scratch_->qvel, scratch_->qvel + m->nv, 0.0);
  mj_kinematics(m, scratch_);
  mj_comPos(m, scratch_);
  mj_comVel(m, scratch_);
  double bias[KitchenModel::kQvel];
  mj_rne(m, scratch_, 0, bias);

  double observed[Kitchen::kObservationSize];
  env.observation(observed);
  const double reach = Kitchen::kActionScale * Kitchen::kSubsteps * m->opt.timestep;  // target change per unit action
  for (int i = 0; i < KitchenModel::kRobotDofs; ++i) {
    const double kp = m->actuator_gainprm[i * mjNGAIN];
    const double desired = i < kJ ? q_des[i] + bias[i] / kp : finger;
    action_out[i] = std::clamp((desired - observed[i]) / reach, -1.0, 1.0);
  }
}

}  // namespace fist
