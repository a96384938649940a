#include "fist/tasks/antmaze/ant_maze.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fist/common/error.h"
#include "fist/envs/mjcf.h"

namespace fist {

MazeCell AntMazeGrid::cell_of(double x, double y) {
  // D4RL's own lookup, int(1 + y / 4), is half a cell off the wall grid; the nearest centre is
  // the cell the ant is actually in.
  return {static_cast<int>(std::floor(y / kScale + 0.5)) + 1, static_cast<int>(std::floor(x / kScale + 0.5)) + 1};
}

std::string AntMazeModel::mjcf(const MazeLayout& layout) {
  std::ostringstream x;
  // D4RL's ant.xml (angles in degrees), with the maze's wall boxes added to the world body.
  x << "<mujoco model=\"ant_maze\">\n"
       "  <compiler inertiafromgeom=\"true\" angle=\"degree\" coordinate=\"local\"/>\n"
       "  <option timestep=\"0.02\" integrator=\"RK4\"/>\n"
       "  <default>\n"
       "    <joint limited=\"true\" armature=\"1\" damping=\"1\"/>\n"
       "    <geom condim=\"3\" conaffinity=\"0\" margin=\"0.01\" friction=\"1 0.5 0.5\" solref=\".02 1\" "
       "solimp=\".8 .8 .01\" density=\"5.0\"/>\n"
       "  </default>\n"
       "  <worldbody>\n"
       "    <geom name=\"floor\" pos=\"0 0 0\" size=\"40 40 40\" type=\"plane\" conaffinity=\"1\" condim=\"3\"/>\n"
       "    <body name=\"torso\" pos=\"0 0 0.75\">\n"
       "      <geom name=\"torso_geom\" type=\"sphere\" size=\"0.25\" pos=\"0 0 0\"/>\n"
       "      <joint name=\"root\" type=\"free\" limited=\"false\" pos=\"0 0 0\" axis=\"0 0 1\" margin=\"0.01\" "
       "armature=\"0\" damping=\"0\"/>\n";
  // Legs 1-4 at 45, 135, 225, 315 degrees; ankle ranges put every foot below the hip.
  struct Leg {
    const char* body;
    int sx, sy;
    const char* ankle_axis;
    const char* ankle_range;
  };
  const Leg legs[4] = {{"front_left_leg", 1, 1, "-1 1 0", "30 70"},
                       {"front_right_leg", -1, 1, "1 1 0", "-70 -30"},
                       {"back_leg", -1, -1, "-1 1 0", "-70 -30"},
                       {"right_back_leg", 1, -1, "1 1 0", "30 70"}};
  for (int k = 0; k < 4; ++k) {
    const Leg& l = legs[k];
    const double a = 0.2 * l.sx, b = 0.2 * l.sy;
    const int n = k + 1;
    x << "      <body name=\"" << l.body << "\" pos=\"0 0 0\">\n"
      << "        <geom name=\"aux_" << n << "_geom\" type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << a << " " << b
      << " 0\"/>\n"
      << "        <body name=\"aux_" << n << "\" pos=\"" << a << " " << b << " 0\">\n"
      << "          <joint name=\"hip_" << n << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"0 0 1\" range=\"-30 30\"/>\n"
      << "          <geom name=\"leg_" << n << "_geom\" type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << a << " " << b
      << " 0\"/>\n"
      << "          <body pos=\"" << a << " " << b << " 0\">\n"
      << "            <joint name=\"ankle_" << n << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << l.ankle_axis
      << "\" range=\"" << l.ankle_range << "\"/>\n"
      << "            <geom name=\"ankle_" << n << "_geom\" type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << 2 * a
      << " " << 2 * b << " 0\"/>\n"
      << "          </body>\n"
      << "        </body>\n"
      << "      </body>\n";
  }
  x << "    </body>\n";
  // Cell (i, j) is a wall box centred at (4 j - 4, 4 i - 4, 1), half-size (2, 2, 1), as D4RL's
  // maze with size scaling 4 and height 0.5 builds it.
  for (const auto& c : layout.wall_cells()) {
    const auto centre = AntMazeGrid::centre(c);
    x << "    <geom name=\"block_" << c.row << "_" << c.col << "\" type=\"box\" pos=\"" << centre[0] << " "
      << centre[1] << " 1\" size=\"2 2 1\" contype=\"1\" conaffinity=\"1\"/>\n";
  }
  x << "  </worldbody>\n"
       "  <actuator>\n";
  // D4RL's actuator order: leg 4 first, then legs 1, 2, 3.
  for (int n : {4, 1, 2, 3})
    x << "    <motor joint=\"hip_" << n << "\" ctrlrange=\"-30 30\" ctrllimited=\"true\"/>\n"
      << "    <motor joint=\"ankle_" << n << "\" ctrlrange=\"-30 30\" ctrllimited=\"true\"/>\n";
  x << "  </actuator>\n"
       "</mujoco>\n";
  return x.str();
}

AntMazeModel::AntMazeModel(const MazeLayout& layout) : layout_(layout) {
  model_ = compile_mjcf(mjcf(layout), "the ant maze '" + layout.name() + "'");
  if (model_->nq != AntMaze::kQpos || model_->nv != AntMaze::kQvel || model_->nu != AntMaze::kActions) {
    const int nq = model_->nq, nv = model_->nv, nu = model_->nu;
    mj_deleteModel(model_);
    throw Error("the ant maze model has unexpected sizes (nq " + std::to_string(nq) + ", nv " + std::to_string(nv) +
                ", nu " + std::to_string(nu) + ")");
  }
}

AntMazeModel::~AntMazeModel() {
  if (model_) mj_deleteModel(model_);
}

AntMaze::AntMaze(const MazeLayout& layout) : AntMaze(std::make_shared<AntMazeModel>(layout)) {}

AntMaze::AntMaze(std::shared_ptr<const AntMazeModel> model) : model_(std::move(model)) {
  data_ = mj_makeData(model_->model());
  if (!data_) throw Error("MuJoCo: cannot allocate simulation data");
  mj_forward(model_->model(), data_);
}

AntMaze::~AntMaze() {
  if (data_) mj_deleteData(data_);
}

void AntMaze::reset_to(const double* start) {
  const mjModel* m = model_->model();
  mj_resetData(m, data_);
  std::copy(start, start + kQpos, data_->qpos);
  std::copy(start + kQpos, start + kQpos + kQvel, data_->qvel);
  mj_forward(m, data_);
}

void AntMaze::reset_at(double x, double y, Rng& rng) {
  const mjModel* m = model_->model();
  double start[kQpos + kQvel];
  for (int k = 0; k < kQpos; ++k) start[k] = m->qpos0[k] + rng.uniform(-0.1, 0.1);
  for (int k = 0; k < kQvel; ++k) start[kQpos + k] = 0.1 * rng.normal();
  start[0] = x;
  start[1] = y;
  reset_to(start);
}

void AntMaze::reset_in_random_cell(Rng& rng) {
  const auto& cells = layout().free_cells();
  const auto centre = AntMazeGrid::centre(cells[rng.below(cells.size())]);
  const double x = centre[0] + rng.uniform(0.0, 1.0);
  const double y = centre[1] + rng.uniform(0.0, 1.0);
  reset_at(x, y, rng);
}

void AntMaze::step(const double* action) {
  const mjModel* m = model_->model();
  for (int k = 0; k < kActions; ++k) {
    const double a = std::isfinite(action[k]) ? action[k] : 0.0;
    data_->ctrl[k] = kActionScale * std::clamp(a, -1.0, 1.0);
  }
  for (int s = 0; s < kFrameSkip; ++s) mj_step(m, data_);
}

void AntMaze::observation(double* out) const {
  std::copy(data_->qpos, data_->qpos + kQpos, out);
  std::copy(data_->qvel, data_->qvel + kQvel, out + kQpos);
}

double AntMaze::step_seconds() const { return kFrameSkip * model_->model()->opt.timestep; }

// Following the ant from behind and above: the whole maze is too large to show the ant at a
// frame's size.
bool AntMaze::render(int width, int height, uint8_t* rgb) {
  RenderCamera camera;
  camera.lookat[0] = data_->qpos[0];
  camera.lookat[1] = data_->qpos[1];
  camera.distance = 12;
  camera.azimuth = 90;
  camera.elevation = -55;
  render_frame(renderer_, model_->model(), data_, camera, width, height, rgb);
  return true;
}

std::vector<double> AntMaze::state() const {
  std::vector<double> s(data_->qpos, data_->qpos + kQpos);
  s.insert(s.end(), data_->qvel, data_->qvel + kQvel);
  s.insert(s.end(), data_->qacc_warmstart, data_->qacc_warmstart + kQvel);
  return s;
}

void AntMaze::set_state(const std::vector<double>& s) {
  if (s.size() != kQpos + kQvel && s.size() != kQpos + 2 * kQvel)
    throw Error("AntMaze state needs 29 values (qpos, qvel) or 43 (with warm start), got " +
                std::to_string(s.size()));
  reset_to(s.data());
  // mj_forward renormalised the torso's quaternion in place; normalising twice can move its last
  // bit, so put back the exact values for the next step to renormalise as the original did.
  std::copy(s.begin(), s.begin() + kQpos, data_->qpos);
  if (s.size() == kQpos + 2 * kQvel) std::copy(s.begin() + kQpos + kQvel, s.end(), data_->qacc_warmstart);
}

std::array<double, 2> AntMaze::position() const { return {data_->qpos[0], data_->qpos[1]}; }
double AntMaze::torso_height() const { return data_->qpos[2]; }
double AntMaze::time() const { return data_->time; }

double AntMaze::distance_to_target() const {
  return std::hypot(data_->qpos[0] - target_[0], data_->qpos[1] - target_[1]);
}

}  // namespace fist
