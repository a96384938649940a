#include "fist/tasks/kitchen/kitchen_expert.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "fist/common/error.h"
#include "fist/tasks/kitchen/kitchen.h"

namespace fist {

namespace {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;

constexpr double kControlPeriod = Kitchen::kSubsteps * 0.002;  // seconds per control step
constexpr double kTurnPerMetre = 8.0;                          // radians of set-point turn per metre of travel
constexpr double kOpen = 0.035, kClosed = 0.0;
// The arm's working posture: every sub-task's waypoints are reachable from it without a joint
// limit in the way (found by a search over random postures, tracking every script; the reset
// posture has the shoulder at its limit and cannot reach the microwave or the lower knob).
constexpr std::array<double, KitchenArm::kArmJoints> kWorkingPosture = {1.104, -0.607, 0.041, -2.985,
                                                                         -1.874, 0.312, 2.429};
constexpr double kReconfigureSpeed = 2.0;  // rad/s per joint on the way to the working posture
constexpr double kMaxJointStep = 0.2;      // radians per control step
// Tolerances, in metres, of waypoints that are not at an object. The arm lags its set point by
// up to 0.5 m on long moves (its joints run at their speed limits), so a tight tolerance there is
// a wait: on the way to an object's front, then backing off it once let go, and the half-way point
// between two sub-tasks where the path is clear of the kettle (near it, cutting the corner knocks
// it over).
constexpr double kPassing = 0.08;
constexpr double kBackingOff = 0.08;
constexpr double kHalfWay = 0.15, kHalfWayInTheOpen = 0.35;
// Steps the hand holds still while the fingers close on a handle, and after they let go.
constexpr int kGripping = 3, kLettingGo = 1;
constexpr double kKettleTilt = 0.7;        // radians from the vertical (see tilted_down)

Quat matrix_quaternion(const double (&rows)[9]) {
  Quat q{};
  mju_mat2Quat(q.data(), rows);
  return q;
}

// The gripper pointing along +y (into the kitchen), fingers opening along x: the reset posture's
// orientation, squared up. Columns of the site frame: x = world z, y = world x, z = world y.
const Quat& forward_orientation() {
  static const Quat q = matrix_quaternion({0, 1, 0, 0, 0, 1, 1, 0, 0});
  return q;
}
// Pointing down, fingers opening along y (for the kettle's handle, which runs along x).
const Quat& downward_orientation() {
  static const Quat q = matrix_quaternion({-1, 0, 0, 0, 1, 0, 0, 0, -1});
  return q;
}
// Pointing down and forward, tilted by `tilt` from the vertical about the x axis, fingers closing
// across the kettle's handle: the wrist stays low and in front of the knob panel while the
// kettle goes under it to the back burner.
Quat tilted_down(double tilt) { return quaternion_multiply(axis_angle_quaternion(1, 0, 0, tilt), downward_orientation()); }

// The forward orientation turned about the vertical by `yaw` (facing a door turned by `yaw`).
Quat yawed(double yaw) { return quaternion_multiply(axis_angle_quaternion(0, 0, 1, yaw), forward_orientation()); }

Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 scaled(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double distance(const Vec3& a, const Vec3& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

KitchenWaypoint manipulation(KitchenWaypoint w) {
  w.until_done = true;
  return w;
}

KitchenWaypoint waypoint(const Vec3& position, const Quat& orientation, double finger, double speed,
                         double tolerance = 0.02, int max_steps = 40, int pause = 0) {
  KitchenWaypoint w;
  w.pose.position = position;
  w.pose.orientation = orientation;
  w.pose.finger = finger;
  w.speed = speed;
  w.tolerance = tolerance;
  w.max_steps = max_steps;
  w.pause = pause;
  return w;
}

// A hinge's world anchor (its axis is vertical for every door in the kitchen).
Vec3 joint_anchor(const Kitchen& env, const char* joint) {
  const mjModel* m = env.model()->model();
  const int id = mj_name2id(m, mjOBJ_JOINT, joint);
  if (id < 0) throw Error(std::string("Kitchen model has no joint '") + joint + "'");
  const double* a = env.data()->xanchor + 3 * id;
  return {a[0], a[1], a[2]};
}

// The point `handle` turned about the vertical axis through `anchor` by `angle`.
Vec3 turned_about(const Vec3& handle, const Vec3& anchor, double angle) {
  const double rx = handle[0] - anchor[0], ry = handle[1] - anchor[1];
  const double c = std::cos(angle), s = std::sin(angle);
  return {anchor[0] + c * rx - s * ry, anchor[1] + s * rx + c * ry, handle[2]};
}

}  // namespace

const std::array<double, KitchenArm::kArmJoints>& KitchenExpert::working_posture() { return kWorkingPosture; }

KitchenExpert::KitchenExpert(std::shared_ptr<const KitchenModel> model, KitchenExpertOptions options)
    : model_(std::move(model)), options_(options), arm_(model_) {}

void KitchenExpert::begin(const Kitchen& env, std::vector<KitchenSubtask> plan, uint64_t seed) {
  rng_.seed_with(seed);
  plan_ = std::move(plan);
  current_ = 0;
  attempts_ = 0;
  speed_factor_ = rng_.uniform(options_.speed_low, options_.speed_high);
  std::copy(env.qpos(), env.qpos() + KitchenArm::kArmJoints, q_des_.begin());
  arm_.set_posture(kWorkingPosture.data());
  reconfiguring_ = true;
  set_point_ = arm_.forward(kWorkingPosture.data(), kOpen);
  if (!plan_.empty()) start_subtask(env);
}

void KitchenExpert::start_subtask(const Kitchen& env) {
  waypoints_ = script(env, plan_[current_]);
  waypoint_ = 0;
  steps_on_waypoint_ = 0;
  paused_ = 0;
  reached_ = false;
}

std::vector<KitchenWaypoint> KitchenExpert::script(const Kitchen& env, KitchenSubtask id) {
  const double j = options_.jitter;
  const auto jitter = [&]() -> Vec3 { return {rng_.uniform(-j, j), rng_.uniform(-j, j), rng_.uniform(-j, j)}; };
  const double fast = 1.0 * speed_factor_, slow = 0.5 * speed_factor_;
  const Vec3 handle = env.handle_position(id);
  const double* q = env.qpos();
  std::vector<KitchenWaypoint> w;
  // Between two sub-tasks the hand passes a point drawn near half way to the next one (added
  // below, once the first waypoint of the sub-task is known); the kettle is taken from above, so
  // the hand turns down on the way there. (Drawing that point back toward the robot cost about 16
  // of a 300-step episode in joint travel on the way from the kettle to the slide cabinet, and
  // no sub-task needed it.)
  const Quat via_orientation = id == KitchenSubtask::Kettle ? tilted_down(kKettleTilt) : forward_orientation();
  switch (id) {
    case KitchenSubtask::BottomBurner:
    case KitchenSubtask::TopBurner: {
      // The closed fingers push one end of the knob's grip bar around the knob's axis (world y):
      // a push 3 cm from the axis turns it where a grip at its middle slips. The top knob is
      // pushed at its upper end, the bottom one at its lower end: the gap between the two bars
      // is narrower than the fingers.
      const int index = kitchen_subtask(id).first;
      const double from = -q[index], to = rng_.uniform(1.3, 1.45);
      const auto at = [&](double angle, double depth) -> Vec3 {
        const double side = id == KitchenSubtask::TopBurner ? 1.0 : -1.0;
        const double x = -0.040 * side, z = 0.033 * side, c = std::cos(angle), s = std::sin(angle);
        return {handle[0] + x * c + z * s, handle[1] + depth, handle[2] - x * s + z * c};
      };
      w.push_back(waypoint(add(at(from, -0.13), jitter()), forward_orientation(), kClosed, fast, kPassing));
      w.push_back(waypoint(at(from, -0.045), forward_orientation(), kClosed, slow, 0.006, 30));
      const int pieces = 6;
      for (int k = 1; k <= pieces; ++k)
        w.push_back(manipulation(waypoint(at(from + (to - from) * k / pieces, -0.045), forward_orientation(), kClosed, 0.6 * slow, 0.03, 12)));
      w.push_back(waypoint(at(to, -0.13), forward_orientation(), kClosed, fast, kBackingOff));
      break;
    }
    case KitchenSubtask::LightSwitch: {
      // Closed fingertips push the switch's lever to the left.
      const Vec3 front = add({handle[0] + 0.07, handle[1] - 0.13, handle[2]}, jitter());
      const Vec3 beside = {handle[0] + 0.07, handle[1] - 0.04, handle[2]};
      const Vec3 pushed = {handle[0] - rng_.uniform(0.06, 0.08), handle[1] - 0.04, handle[2]};
      w.push_back(waypoint(front, forward_orientation(), kClosed, fast, kPassing));
      w.push_back(waypoint(beside, forward_orientation(), kClosed, slow, 0.01, 30));
      w.push_back(manipulation(waypoint(pushed, forward_orientation(), kClosed, slow, 0.015, 40, 1)));
      w.push_back(waypoint({pushed[0], pushed[1] - 0.1, pushed[2]}, forward_orientation(), kClosed, fast, kBackingOff));
      break;
    }
    case KitchenSubtask::SlideCabinet: {
      // The fingers close around the door's vertical handle and slide it to the right.
      const double opened = q[19];
      const double travel = std::max(0.0, rng_.uniform(0.40, 0.43) - opened);
      const Vec3 front = add({handle[0], handle[1] - 0.13, handle[2]}, jitter());
      const Vec3 in = {handle[0], handle[1] - 0.025, handle[2]};
      const Vec3 slid = {handle[0] + travel, in[1], in[2]};
      w.push_back(waypoint(front, forward_orientation(), kOpen, fast, kPassing));
      w.push_back(waypoint(in, forward_orientation(), kOpen, slow, 0.01, 30));
      w.push_back(waypoint(in, forward_orientation(), 0.012, slow, 1.0, 30, kGripping - 1));
      w.push_back(manipulation(waypoint(slid, forward_orientation(), 0.012, slow, 0.015, 60)));
      w.push_back(waypoint(slid, forward_orientation(), kOpen, slow, 1.0, 30, kLettingGo));
      w.push_back(waypoint({slid[0], slid[1] - 0.12, slid[2]}, forward_orientation(), kOpen, fast, kBackingOff));
      break;
    }
    case KitchenSubtask::HingeCabinet: {
      // The closed fingers push the left side of the door's vertical handle: pushed to the right,
      // the handle turns the door open about its hinge even from closed (a grip on the handle
      // slips after about 0.2 rad, the door resists more than the fingers hold). The hand follows
      // the handle, pressed into it, until the door is open.
      const Vec3 anchor = joint_anchor(env, "rightdoorhinge");
      const double angle = q[21];
      // The fingers' right face against the bar, the bar at the fingers' base so that they stay
      // on it as the handle swings toward the robot.
      const Vec3 left_of = {-0.055, 0.0, 0.0};
      const Vec3 start = add(handle, left_of);
      w.push_back(waypoint(add(add(start, {-0.02, -0.08, 0}), jitter()), forward_orientation(), kClosed, fast, kPassing));
      // (The fingers meet the bar short of `start`: give up on it after 3 steps.)
      w.push_back(waypoint(start, forward_orientation(), kClosed, slow, 0.03, 3));
      KitchenWaypoint push = manipulation(waypoint(start, forward_orientation(), kClosed, slow, 0.0, 60));
      // Metres into the handle (the arm's lag is the push), to the right and half as much toward
      // the robot: pushed only to the right, the bar is pushed toward the hinge at first and turns
      // the door slowly; the friction of the fingers on it adds to the turning force.
      const double press = rng_.uniform(0.08, 0.1);
      push.track = [anchor, handle, angle, left_of, press](const Kitchen& scene) {
        return add(add(turned_about(handle, anchor, scene.qpos()[21] - angle), left_of), {press, -0.5 * press, 0.0});
      };
      w.push_back(push);
      KitchenWaypoint away = waypoint(start, forward_orientation(), kClosed, fast, kPassing);
      away.track = [anchor, handle, angle, left_of](const Kitchen& scene) {
        return add(add(turned_about(handle, anchor, scene.qpos()[21] - angle), left_of), {-0.05, -0.1, 0.0});
      };
      w.push_back(away);
      break;
    }
    case KitchenSubtask::Microwave: {
      // Grip the door's vertical handle and walk it around the hinge. The hand faces the door at
      // first and turns, over the arc, by 1.4 rad more than the door does, so that the arm can
      // still reach the handle where the door ends (the microwave opens toward the robot's side).
      const Vec3 anchor = joint_anchor(env, "microjoint");
      const double angle = q[22];
      const double yaw0 = 0.3;  // the microwave stands turned by 0.3 rad
      const double goal = -rng_.uniform(0.85, 0.95);
      const double off0 = 0.0, off1 = 1.4;
      const double lift = 0.05;  // the handle is gripped above its middle
      const Vec3 grip = {handle[0], handle[1], handle[2] + lift};
      const auto yaw_at = [&](double a) {
        const double f = std::abs(goal - angle) > 1e-9 ? (a - angle) / (goal - angle) : 1.0;
        return yaw0 + a + off0 + (off1 - off0) * f;
      };
      const auto approach = [&](double a) -> Vec3 {
        const double yaw = yaw_at(a);
        return {-std::sin(yaw), std::cos(yaw), 0.0};
      };
      const Vec3 d0 = approach(angle);
      const Vec3 front = add(add(grip, scaled(d0, -0.13)), jitter());
      // The bar sits 1 cm short of the end-effector point, between the fingers: 2.5 cm short
      // (fingertips only) the handle slipped out under small action noise; at the point itself
      // the fingers often met the bar on the way in and pushed the door off the script's arc.
      const double depth = -0.01;
      const Vec3 in = add(grip, scaled(d0, depth));
      w.push_back(waypoint(front, yawed(yaw_at(angle)), kOpen, fast, kPassing));
      w.push_back(waypoint(in, yawed(yaw_at(angle)), kOpen, slow, 0.01, 30));
      w.push_back(waypoint(in, yawed(yaw_at(angle)), kClosed, slow, 1.0, 30, kGripping));
      const int pieces = 8;
      Vec3 last = in;
      for (int k = 1; k <= pieces; ++k) {
        const double a = angle + (goal - angle) * k / pieces;
        last = add(turned_about(grip, anchor, a - angle), scaled(approach(a), depth));
        w.push_back(manipulation(waypoint(last, yawed(yaw_at(a)), kClosed, slow, 0.03, 25)));
      }
      w.push_back(waypoint(last, yawed(yaw_at(goal)), kOpen, slow, 1.0, 30, kLettingGo));
      w.push_back(waypoint(add(last, scaled(approach(goal), -0.12)), yawed(yaw_at(goal)), kOpen, fast, kBackingOff));
      break;
    }
    case KitchenSubtask::Kettle: {
      // Grip the handle from above, lift, carry it to the back burner, set it down, let go.
      const auto& spec = kitchen_subtask(KitchenSubtask::Kettle);
      const double tilt = kKettleTilt;
      const Quat grasp = tilted_down(tilt);
      const Vec3 down = {0, std::sin(tilt), -std::cos(tilt)};  // the approach direction
      const Vec3 lift = {0, 0, 0.04};
      const Vec3 body = {q[23], q[24], q[25]};
      const Vec3 grip_offset = {handle[0] - body[0], handle[1] - body[1], handle[2] - body[2]};
      const Vec3 place = add({spec.goal[0] + rng_.uniform(-0.02, 0.02), spec.goal[1] + rng_.uniform(-0.02, 0.02),
                              spec.goal[2] + 0.005},
                             add(grip_offset, scaled(down, -0.02)));
      const Vec3 above = add(add(handle, scaled(down, -0.13)), jitter());
      const Vec3 in = add(handle, scaled(down, -0.02));
      w.push_back(waypoint(above, grasp, 0.04, fast, kPassing));
      w.push_back(waypoint(in, grasp, 0.04, slow, 0.01, 30));
      w.push_back(waypoint(in, grasp, kClosed, slow, 1.0, 30, kGripping));
      w.push_back(waypoint(add(in, lift), grasp, kClosed, slow, 0.02, 30));
      w.push_back(waypoint(add(place, lift), grasp, kClosed, slow, 0.02, 60));
      w.push_back(waypoint(place, grasp, kClosed, slow, 0.015, 30, 2));
      w.push_back(waypoint(place, grasp, 0.04, slow, 1.0, 30, kLettingGo));
      w.push_back(waypoint(add(place, scaled(down, -0.14)), grasp, 0.04, fast, kBackingOff));
      break;
    }
  }
  const Vec3 from = env.end_effector_position(), to = w.front().pose.position;
  if (distance(from, to) > 0.25) {
    const Vec3 middle = add(scaled(add(from, to), 0.5), scaled(jitter(), 3.0));
    const bool in_the_open = id == KitchenSubtask::Microwave || id == KitchenSubtask::HingeCabinet;
    w.insert(w.begin(), waypoint(middle, via_orientation, w.front().pose.finger, fast, in_the_open ? kHalfWayInTheOpen : kHalfWay));
  }
  return w;
}

void KitchenExpert::act(const Kitchen& env, double* action) {
  if (finished()) {
    arm_.action(env, q_des_.data(), set_point_.finger, action);
    return;
  }
  if (reconfiguring_) {
    // Joint by joint to the working posture, then on to the first waypoint in Cartesian space.
    const double step = kReconfigureSpeed * speed_factor_ * kControlPeriod;
    bool there = true;
    for (size_t i = 0; i < q_des_.size(); ++i) {
      const double gap = kWorkingPosture[i] - q_des_[i];
      q_des_[i] += std::clamp(gap, -step, step);
      there = there && std::abs(gap) <= step;
    }
    arm_.action(env, q_des_.data(), kOpen, action);
    for (int i = 0; i < KitchenModel::kRobotDofs; ++i)
      action[i] = std::clamp(action[i] + options_.action_noise * rng_.normal(), -1.0, 1.0);
    if (there) reconfiguring_ = false;
    return;
  }
  KitchenWaypoint& target = waypoints_[waypoint_];
  if (target.track) target.pose.position = target.track(env);
  // The set point walks toward the waypoint: position at the waypoint's speed, orientation in step.
  const double step = target.speed * kControlPeriod;
  const double gap = distance(set_point_.position, target.pose.position);
  double turn[3];
  mju_subQuat(turn, target.pose.orientation.data(), set_point_.orientation.data());
  const double angle = mju_norm3(turn);
  const double fraction_position = gap > step ? step / gap : 1.0;
  const double fraction_turn = angle > kTurnPerMetre * step ? kTurnPerMetre * step / angle : 1.0;
  for (int k = 0; k < 3; ++k)
    set_point_.position[static_cast<size_t>(k)] +=
        (target.pose.position[static_cast<size_t>(k)] - set_point_.position[static_cast<size_t>(k)]) * fraction_position;
  double partial[3] = {turn[0] * fraction_turn, turn[1] * fraction_turn, turn[2] * fraction_turn};
  mju_quatIntegrate(set_point_.orientation.data(), partial, 1.0);
  set_point_.finger = target.pose.finger;

  // The joint targets move at most kMaxJointStep per step, so that the arm keeps up with them
  // (a large turn of the hand can ask for large joint moves at once).
  std::array<double, KitchenArm::kArmJoints> solved{};
  arm_.solve(q_des_.data(), set_point_, solved.data());
  for (size_t i = 0; i < solved.size(); ++i)
    q_des_[i] += std::clamp(solved[i] - q_des_[i], -kMaxJointStep, kMaxJointStep);
  arm_.action(env, q_des_.data(), set_point_.finger, action);
  for (int i = 0; i < KitchenModel::kRobotDofs; ++i)
    action[i] = std::clamp(action[i] + options_.action_noise * rng_.normal(), -1.0, 1.0);

  // Progress through the script.
  ++steps_on_waypoint_;
  const bool arrived = fraction_position == 1.0 && fraction_turn == 1.0;
  const KitchenSubtask id_now = plan_[current_];
  if (target.until_done && kitchen_subtask_distance(id_now, env.qpos()) < 0.6 * kKitchenCompletionRadius) {
    // Done early: skip the rest of the manipulation, go on with what follows it.
    while (waypoint_ + 1 < waypoints_.size() && waypoints_[waypoint_ + 1].until_done) ++waypoint_;
    reached_ = true;
    paused_ = 0;
  } else if (!reached_ && arrived) {
    const Vec3 at = env.end_effector_position();
    if (distance(at, target.pose.position) <= target.tolerance || steps_on_waypoint_ >= target.max_steps) {
      reached_ = true;
      paused_ = target.pause;
      if (rng_.uniform() < options_.pause_probability) paused_ += 1 + static_cast<int>(rng_.below(options_.pause_max));
    }
  } else if (!reached_ && steps_on_waypoint_ >= 2 * target.max_steps) {
    reached_ = true;  // the set point never arrived (blocked); move on
  }
  if (reached_ && paused_-- <= 0) {
    ++waypoint_;
    steps_on_waypoint_ = 0;
    reached_ = false;
    if (waypoint_ >= waypoints_.size()) {
      const KitchenSubtask id = plan_[current_];
      if (!kitchen_subtask_complete(id, env.qpos()) && attempts_ < options_.retries) {
        ++attempts_;
        start_subtask(env);
        return;
      }
      ++current_;
      attempts_ = 0;
      if (!finished()) start_subtask(env);
    }
  }
}

}  // namespace fist
