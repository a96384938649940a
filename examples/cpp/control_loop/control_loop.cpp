// A control loop on fist's policy runtime: loads a policy bundle, then replays recorded episodes
// (observations the robot would read) through it, step by step, as a robot's loop calls it, and
// checks every action against the one recorded. Prints the time per step (median, p99).
//
//   control_loop policy.safetensors episodes.csv
//
// episodes.csv: a header, then one row per step: episode, seed (the policy's seed for that
// episode), obs_0..obs_{S-1}, action_0..action_{A-1}, doubles as %.17g (exact). The example
// train_and_export writes one from the library's own PointMaze.
#include <fist/runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Step {
  long long episode = 0;
  unsigned long long seed = 0;
  std::vector<double> observation, action;
};

std::vector<Step> read_episodes(const std::string& path, int64_t S, int64_t A) {
  std::ifstream in(path);
  if (!in) throw fist::Error(path + ": cannot open the recorded episodes");
  std::string line;
  std::getline(in, line);  // the header
  std::vector<Step> steps;
  for (int row = 2; std::getline(in, line); ++row) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (static_cast<int64_t>(cells.size()) != 2 + S + A)
      throw fist::Error(path + ": row " + std::to_string(row) + " has " + std::to_string(cells.size()) +
                        " values, expected " + std::to_string(2 + S + A) + " for the policy's sizes");
    Step s;
    s.episode = std::stoll(cells[0]);
    s.seed = std::stoull(cells[1]);
    for (int64_t k = 0; k < S; ++k) s.observation.push_back(std::strtod(cells[2 + k].c_str(), nullptr));
    for (int64_t k = 0; k < A; ++k) s.action.push_back(std::strtod(cells[2 + S + k].c_str(), nullptr));
    steps.push_back(std::move(s));
  }
  return steps;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s policy.safetensors episodes.csv\n", argv[0]);
    return 2;
  }
  try {
    const auto t_load = std::chrono::steady_clock::now();
    fist::Policy policy = fist::load_policy(argv[1]);
    const double load_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_load).count();
    const int64_t S = policy.observation_size(), A = policy.action_size();
    std::printf("loaded %s in %.1f ms: observations of %lld, actions of %lld, %lld demo states, H = %lld\n", argv[1],
                load_ms, static_cast<long long>(S), static_cast<long long>(A),
                static_cast<long long>(policy.demo_states()), static_cast<long long>(policy.horizon()));
    const std::vector<Step> steps = read_episodes(argv[2], S, A);
    std::vector<double> action(static_cast<size_t>(A));  // allocated once, before the loop
    std::vector<double> micros;
    micros.reserve(steps.size());
    long long episode = -1, mismatches = 0;
    for (const Step& s : steps) {
      if (s.episode != episode) {  // a new episode: the robot resets the policy with its seed
        episode = s.episode;
        policy.reset(s.seed);
      }
      const auto t0 = std::chrono::steady_clock::now();
      policy.act(s.observation.data(), S, action.data(), A);
      micros.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
      if (!std::equal(action.begin(), action.end(), s.action.begin())) ++mismatches;
    }
    if (steps.empty()) throw fist::Error(std::string(argv[2]) + ": no recorded step");
    std::sort(micros.begin(), micros.end());
    std::printf("%zu steps of %lld episodes: %lld actions differ from the recorded ones; %.2f us median, %.2f us p99 "
                "per step\n",
                steps.size(), episode + 1, mismatches, micros[micros.size() / 2], micros[micros.size() * 99 / 100]);
    return mismatches == 0 ? 0 : 1;
  } catch (const fist::Error& e) {
    std::fprintf(stderr, "control_loop: %s\n", e.what());
    return 1;
  }
}
