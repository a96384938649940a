#include "fist/tasks/pointmaze/point_maze.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fist/common/error.h"
#include "fist/envs/mjcf.h"

namespace fist {

std::string PointMazeModel::mjcf(const MazeLayout& layout) {
  std::ostringstream x;
  // Cell (i, j) of the layout is a wall box centred at world (i + 1, j + 1); the point's body sits
  // at world (1.2, 1.2), so qpos (i, j) is world (i + 1.2, j + 1.2), exactly as in D4RL.
  x << "<mujoco model=\"point_maze\">\n"
       "  <compiler inertiafromgeom=\"true\" angle=\"radian\"/>\n"
       "  <option timestep=\"0.01\" gravity=\"0 0 0\" iterations=\"20\" integrator=\"Euler\"/>\n"
       "  <default>\n"
       "    <joint damping=\"1\" limited=\"false\"/>\n"
       "    <geom friction=\".5 .1 .1\" density=\"1000\" margin=\"0.002\" condim=\"1\" contype=\"2\" "
       "conaffinity=\"1\"/>\n"
       "  </default>\n"
       "  <worldbody>\n"
       // The ground touches the sphere only along z, which no joint can move: leaving it out of
       // collision changes no trajectory and saves a contact per step.
       "    <geom name=\"ground\" type=\"plane\" size=\"40 40 0.25\" pos=\"0 0 -0.1\" contype=\"0\" "
       "conaffinity=\"0\" rgba=\"0.85 0.85 0.8 1\"/>\n"
       "    <body name=\"particle\" pos=\"1.2 1.2 0\">\n"
       "      <geom name=\"particle_geom\" type=\"sphere\" size=\"0.1\" contype=\"1\" rgba=\"0.85 0.2 0.1 1\"/>\n"
       "      <joint name=\"ball_x\" type=\"slide\" pos=\"0 0 0\" axis=\"1 0 0\"/>\n"
       "      <joint name=\"ball_y\" type=\"slide\" pos=\"0 0 0\" axis=\"0 1 0\"/>\n"
       "    </body>\n";
  for (const auto& c : layout.wall_cells())
    x << "    <geom name=\"wall_" << c.row << "_" << c.col << "\" type=\"box\" pos=\"" << c.row + 1 << " "
      << c.col + 1 << " 0\" size=\"0.5 0.5 0.2\" rgba=\"0.3 0.32 0.4 1\"/>\n";  // colours: render() only
  x << "  </worldbody>\n"
       "  <actuator>\n"
       "    <motor joint=\"ball_x\" ctrlrange=\"-1 1\" ctrllimited=\"true\" gear=\"100\"/>\n"
       "    <motor joint=\"ball_y\" ctrlrange=\"-1 1\" ctrllimited=\"true\" gear=\"100\"/>\n"
       "  </actuator>\n"
       "</mujoco>\n";
  return x.str();
}

PointMazeModel::PointMazeModel(const MazeLayout& layout) : layout_(layout) {
  model_ = compile_mjcf(mjcf(layout), "the maze '" + layout.name() + "'");
}

PointMazeModel::~PointMazeModel() {
  if (model_) mj_deleteModel(model_);
}

PointMaze::PointMaze(const MazeLayout& layout) : PointMaze(std::make_shared<PointMazeModel>(layout)) {}

PointMaze::PointMaze(std::shared_ptr<const PointMazeModel> model) : model_(std::move(model)) {
  data_ = mj_makeData(model_->model());
  if (!data_) throw Error("MuJoCo: cannot allocate simulation data");
  reset_to(0.0, 0.0);
}

PointMaze::~PointMaze() {
  if (data_) mj_deleteData(data_);
}

void PointMaze::reset(uint64_t seed) {
  rng_.seed_with(seed);
  reset();
}

void PointMaze::reset() {
  const auto& cells = layout().free_cells();
  const MazeCell c = cells[rng_.below(cells.size())];
  const double x = c.row + rng_.uniform(-0.1, 0.1);
  const double y = c.col + rng_.uniform(-0.1, 0.1);
  const double vx = rng_.normal() * 0.1;
  const double vy = rng_.normal() * 0.1;
  reset_to(x, y, vx, vy);
}

void PointMaze::reset_to(double x, double y, double vx, double vy) {
  const mjModel* m = model_->model();
  mj_resetData(m, data_);
  data_->qpos[0] = x;
  data_->qpos[1] = y;
  data_->qvel[0] = vx;
  data_->qvel[1] = vy;
  mj_forward(m, data_);
}

void PointMaze::step(const double* action) {
  const mjModel* m = model_->model();
  for (int k = 0; k < 2; ++k) {
    const double a = std::isfinite(action[k]) ? action[k] : 0.0;
    data_->ctrl[k] = std::clamp(a, -1.0, 1.0);
    data_->qvel[k] = std::clamp(data_->qvel[k], -kMaxSpeed, kMaxSpeed);
  }
  mj_step(m, data_);
}

void PointMaze::observation(double* out) const {
  out[0] = data_->qpos[0];
  out[1] = data_->qpos[1];
  out[2] = data_->qvel[0];
  out[3] = data_->qvel[1];
}

std::array<double, 2> PointMaze::position() const { return {data_->qpos[0], data_->qpos[1]}; }
std::array<double, 2> PointMaze::velocity() const { return {data_->qvel[0], data_->qvel[1]}; }

double PointMaze::distance_to_target() const {
  return std::hypot(data_->qpos[0] - target_[0], data_->qpos[1] - target_[1]);
}

bool PointMaze::success() const { return distance_to_target() <= kSuccessRadius; }

double PointMaze::step_seconds() const { return model_->model()->opt.timestep; }

// Top-down over the whole maze (walls stand at (row + 1, col + 1)).
bool PointMaze::render(int width, int height, uint8_t* rgb) {
  const MazeLayout& maze = layout();
  RenderCamera camera;
  camera.lookat[0] = (maze.rows() + 1) / 2.0;
  camera.lookat[1] = (maze.cols() + 1) / 2.0;
  camera.distance = std::max(maze.rows(), maze.cols()) + 1.5;  // the maze fills a 4:3 frame
  camera.azimuth = 180;  // rows down the frame, columns across, as the layout is written
  camera.elevation = -90;
  render_frame(renderer_, model_->model(), data_, camera, width, height, rgb);
  return true;
}

std::vector<double> PointMaze::state() const {
  return {data_->qpos[0], data_->qpos[1], data_->qvel[0], data_->qvel[1], data_->qacc_warmstart[0],
          data_->qacc_warmstart[1]};
}

void PointMaze::set_state(const std::vector<double>& s) {
  if (s.size() != 6 && s.size() != 4)
    throw Error("PointMaze state needs 4 values (qpos, qvel) or 6 (with warm start), got " +
                std::to_string(s.size()));
  reset_to(s[0], s[1], s[2], s[3]);
  if (s.size() == 6) {
    data_->qacc_warmstart[0] = s[4];
    data_->qacc_warmstart[1] = s[5];
  }
}

}  // namespace fist
