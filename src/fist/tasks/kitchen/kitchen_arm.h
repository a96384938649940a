#pragma once
// Cartesian control of the Kitchen's Franka arm through the environment's own action interface,
// as a tele-operator's device would drive it (docs/design.md, Kitchen expert): damped
// least-squares inverse kinematics of the end-effector site (position and orientation, with a
// posture bias in the null space), gravity feed-forward on the servo targets (target = q_des +
// gravity / kp, without which the arm sags), and the 9-d velocity action that puts the servo
// targets there from the observed joint positions.
#include <array>
#include <memory>

struct mjData_;

namespace fist {

class Kitchen;
class KitchenModel;

// A gripper pose: the end-effector site's world position and orientation (unit quaternion
// w, x, y, z), and the opening of each finger (0 closed .. 0.04 open).
struct GripperPose {
  std::array<double, 3> position{};
  std::array<double, 4> orientation{1, 0, 0, 0};
  double finger = 0.0;
};

class KitchenArm {
 public:
  static constexpr int kArmJoints = 7;

  explicit KitchenArm(std::shared_ptr<const KitchenModel> model);
  ~KitchenArm();
  KitchenArm(const KitchenArm&) = delete;
  KitchenArm& operator=(const KitchenArm&) = delete;

  // The end-effector pose of arm joint positions `q` (7; fingers as in `finger`).
  GripperPose forward(const double* q, double finger = 0.0);
  // Joint positions (7) that put the end effector at `target`, by damped least squares from
  // `q_start`, within the joint limits. Returns the remaining position error in metres.
  double solve(const double* q_start, const GripperPose& target, double* q_out, int iterations = 12);
  // The action (9) that sends the servos to arm joints `q_des` (7, with gravity feed-forward) and
  // the fingers to `finger`, from the environment's current observation; clipped to [-1, 1].
  void action(const Kitchen& env, const double* q_des, double finger, double* action_out);

  // The posture (7) the solver's null-space term pulls toward; the reset posture by default.
  void set_posture(const double* q);
  const std::array<double, kArmJoints>& posture() const { return rest_; }

 private:
  std::shared_ptr<const KitchenModel> model_;
  mjData_* scratch_ = nullptr;  // kinematics and gravity without touching the environment's data
  std::array<double, kArmJoints> rest_{};
};

// Orientation helpers (quaternions w, x, y, z).
std::array<double, 4> quaternion_multiply(const std::array<double, 4>& a, const std::array<double, 4>& b);
// Rotation by `angle` (radians) about the unit axis (x, y, z).
std::array<double, 4> axis_angle_quaternion(double x, double y, double z, double angle);
// The rotation angle (radians, 0 .. pi) between two orientations.
double orientation_distance(const std::array<double, 4>& a, const std::array<double, 4>& b);

}  // namespace fist
