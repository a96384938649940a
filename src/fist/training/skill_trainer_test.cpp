#include "fist/training/skill_trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "fist/common/atomic_file.h"
#include "fist/common/build_info.h"
#include "fist/common/error.h"
#include "fist/common/test_support.h"
#include "fist/tasks/pointmaze/maze_data.h"
#include "fist/training/batches.h"
#include "fist/models/radam.h"
#include "fist/models/torch_setup.h"
#include "fist/training/checkpoint.h"
#include "fist/training/training_loop.h"

namespace fist {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  return test_path("skill_trainer_" + name);
}

const Dataset& maze_data() {
  static const Dataset data = [] {
    MazeDataConfig c;
    c.transitions = 20000;
    c.seed = 5;
    return generate_maze_data(MazeLayout::builtin("left-blocked"), c);
  }();
  return data;
}

const Dataset& maze_demos() {
  static const Dataset demos = [] {
    MazeDemoConfig c;
    c.count = 3;
    c.seed = 1;
    return generate_maze_demos(MazeLayout::builtin("large"), maze_region("left").target, c);
  }();
  return demos;
}

// A small model (hidden 32) so that each test stays well under a few seconds on one core.
SkillTrainingConfig small_config() {
  SkillTrainingConfig c;
  c.model.encoder_step_width = 32;
  c.model.encoder_hidden = 32;
  c.model.encoder_embed = 16;
  c.model.decoder_hidden = 32;
  c.model.decoder_blocks = 2;
  c.model.inverse_hidden = 32;
  c.model.inverse_blocks = 2;
  c.batch_size = 64;
  c.steps = 20;
  c.checkpoint_every = 5;
  c.log_every = 4;
  c.validate_every = 6;
  c.seed = 3;
  c.progress = false;
  return c;
}

void expect_same_tensors(const torch::nn::Module& a, const torch::nn::Module& b) {
  const auto pa = a.named_parameters(), pb = b.named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) {
    ASSERT_TRUE(pb.contains(item.key())) << item.key();
    EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
  }
  const auto ba = a.named_buffers(), bb = b.named_buffers();
  ASSERT_EQ(ba.size(), bb.size());
  for (const auto& item : ba) EXPECT_TRUE(torch::equal(item.value(), bb[item.key()])) << item.key();
}

std::vector<nlohmann::json> read_log(const std::string& dir) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(read_text_file((fs::path(dir) / "log.jsonl").string()));
  std::string line;
  while (std::getline(in, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// ---- checkpoints ----

template <typename State>
void expect_same_optimizer_state(torch::optim::Optimizer& a, torch::optim::Optimizer& b,
                                 const std::vector<torch::Tensor>& pa, const std::vector<torch::Tensor>& pb) {
  ASSERT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size(); ++i) {
    const auto ka = c10::guts::to_string(pa[i].unsafeGetTensorImpl());
    const auto kb = c10::guts::to_string(pb[i].unsafeGetTensorImpl());
    ASSERT_TRUE(a.state().count(ka)) << i;
    ASSERT_TRUE(b.state().count(kb)) << i;
    const auto& sa = static_cast<const State&>(*a.state().at(ka));
    const auto& sb = static_cast<const State&>(*b.state().at(kb));
    EXPECT_EQ(sa.step(), sb.step());
    EXPECT_TRUE(torch::equal(sa.exp_avg(), sb.exp_avg())) << i;
    EXPECT_TRUE(torch::equal(sa.exp_avg_sq(), sb.exp_avg_sq())) << i;
  }
}

TEST(SkillTrainer, CheckpointRoundTripsBitExact) {
  set_torch_threads(1);
  const std::string dir = fresh_dir("checkpoint");
  auto config = small_config();
  config.model.state_dim = 4;
  config.model.action_dim = 2;
  const WindowSampler sampler(maze_data(), split_episodes(maze_data()));
  for (const std::string kind : {"radam", "adam"}) {
    seed_torch(1);
    SkillModel model(config.model);
    std::unique_ptr<torch::optim::Optimizer> opt;
    if (kind == "radam")
      opt = std::make_unique<RAdam>(model->parameters(), RAdamOptions(1e-3));
    else
      opt = std::make_unique<torch::optim::Adam>(model->parameters(), torch::optim::AdamOptions(1e-3));
    Rng rng(7);
    for (int s = 0; s < 3; ++s) {
      auto losses = model->loss(sample_skill_batch(sampler, rng, 32));
      opt->zero_grad();
      losses.total.backward();
      opt->step();
    }
    TrainerState saved;
    saved.step = 3;
    saved.rng = rng.state();
    saved.extra_json = R"({"x": 1})";
    const std::string path = dir + "/" + kind + ".pt";
    save_checkpoint(path, *model, *opt, saved);
    const auto torch_state = torch_cpu_rng_state();

    seed_torch(99);  // different initial weights and generator state
    SkillModel other(config.model);
    std::unique_ptr<torch::optim::Optimizer> other_opt;
    if (kind == "radam")
      other_opt = std::make_unique<RAdam>(other->parameters(), RAdamOptions(1e-3));
    else
      other_opt = std::make_unique<torch::optim::Adam>(other->parameters(), torch::optim::AdamOptions(1e-3));
    const TrainerState loaded = load_checkpoint(path, *other, *other_opt);
    expect_same_tensors(*model, *other);
    if (kind == "radam")
      expect_same_optimizer_state<RAdamParamState>(*opt, *other_opt, model->parameters(), other->parameters());
    else
      expect_same_optimizer_state<torch::optim::AdamParamState>(*opt, *other_opt, model->parameters(),
                                                                other->parameters());
    EXPECT_EQ(loaded.step, 3);
    EXPECT_EQ(loaded.extra_json, saved.extra_json);
    EXPECT_EQ(loaded.rng.s, saved.rng.s);
    EXPECT_EQ(loaded.rng.has_spare, saved.rng.has_spare);
    EXPECT_TRUE(torch::equal(loaded.torch_rng, torch_state));

    // One more step from both gives identical parameters.
    Rng ra(0), rb(0);
    ra.set_state(saved.rng);
    rb.set_state(loaded.rng);
    set_torch_cpu_rng_state(torch_state);
    auto la = model->loss(sample_skill_batch(sampler, ra, 32));
    opt->zero_grad();
    la.total.backward();
    opt->step();
    set_torch_cpu_rng_state(loaded.torch_rng);
    auto lb = other->loss(sample_skill_batch(sampler, rb, 32));
    other_opt->zero_grad();
    lb.total.backward();
    other_opt->step();
    EXPECT_EQ(la.total.item<double>(), lb.total.item<double>());
    expect_same_tensors(*model, *other);
  }
  expect_error(
      [&] {
        SkillModel m(config.model);
        RAdam o(m->parameters());
        load_checkpoint(dir + "/missing.pt", *m, o);
      },
      {dir + "/missing.pt", "no such checkpoint"});
}

// ---- the run directory contract ----

TEST(SkillTrainer, KilledAndResumedRunEndsWithTheSameParameters) {
  auto config = small_config();
  config.validation_fraction = 0.2;
  const std::string straight = fresh_dir("straight"), resumed = fresh_dir("resumed");
  const auto a = train_skills(maze_data(), config, straight);
  EXPECT_EQ(a.steps, 20);
  EXPECT_FALSE(a.from_cache);
  for (const char* f : {"config.json", "log.jsonl", "checkpoint.pt", "model.pt", "result.json"})
    EXPECT_TRUE(fs::exists(fs::path(straight) / f)) << f;

  TrainingHooks kill;
  kill.stop_after_step = 13;  // last checkpoint at 10
  const auto partial = train_skills(maze_data(), config, resumed, "", kill);
  EXPECT_EQ(partial.steps, 13);
  EXPECT_FALSE(fs::exists(fs::path(resumed) / "model.pt"));
  EXPECT_TRUE(fs::exists(fs::path(resumed) / "checkpoint.pt"));
  const auto b = train_skills(maze_data(), config, resumed);
  EXPECT_EQ(b.steps, 20);
  EXPECT_FALSE(b.from_cache);

  const auto ma = load_skill_model(a.model_path), mb = load_skill_model(b.model_path);
  expect_same_tensors(*ma, *mb);
  EXPECT_EQ(a.final_metrics, b.final_metrics);
  ASSERT_TRUE(a.final_metrics.count("rec"));
  ASSERT_TRUE(a.final_metrics.count("val_rec"));

  // The log of the resumed run holds the same lines (timings aside) as the uninterrupted one.
  const auto la = read_log(straight), lb = read_log(resumed);
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 0; i < la.size(); ++i) {
    EXPECT_EQ(la[i]["step"], lb[i]["step"]) << i;
    for (const char* k : {"rec", "kl", "inverse_prior", "total", "val_rec"})
      if (la[i].contains(k)) EXPECT_EQ(la[i][k], lb[i][k]) << i << " " << k;
  }
  EXPECT_TRUE(la.front().contains("windows_per_second"));
  EXPECT_TRUE(la.front().contains("lr"));
  EXPECT_TRUE(la.front().contains("elapsed"));
}

TEST(SkillTrainer, RerunIsCachedAndAChangedConfigIsAnError) {
  auto config = small_config();
  config.steps = 6;
  const std::string dir = fresh_dir("cache");
  const auto first = train_skills(maze_data(), config, dir);
  EXPECT_FALSE(first.from_cache);
  auto again_config = config;
  again_config.threads = 2;  // not part of the comparison
  again_config.progress = true;
  const auto again = train_skills(maze_data(), again_config, dir);
  set_torch_threads(1);
  EXPECT_TRUE(again.from_cache);
  EXPECT_EQ(again.steps, first.steps);
  EXPECT_EQ(again.final_metrics, first.final_metrics);
  EXPECT_EQ(again.model_path, first.model_path);

  auto changed = config;
  changed.learning_rate = 5e-4;
  try {
    train_skills(maze_data(), changed, dir);
    FAIL() << "a different config in an existing directory must be an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(dir), std::string::npos) << message;
    EXPECT_NE(message.find("learning_rate"), std::string::npos) << message;
  }
  // Other data in the same directory is not mistaken for the cached run either.
  Dataset other = maze_data();
  other.actions.at(100, 0) = 0.125;
  expect_error([&] { train_skills(other, config, dir); }, {dir, "different settings", "inputs.data_fingerprint"});
}

// config.json records the build that started the run, as a record: a run another build started
// (the stage cache's entry from an older fist) is the same run, still reused.
TEST(SkillTrainer, ConfigRecordsTheCodeThatStartedTheRunWhichDoesNotDecideReuse) {
  auto config = small_config();
  config.steps = 4;
  const std::string dir = fresh_dir("code_version");
  train_skills(maze_data(), config, dir);
  auto written = nlohmann::json::parse(read_text_file(dir + "/config.json"));
  EXPECT_EQ(written.at("code"), build_info_json());
  EXPECT_FALSE(written.at("code").at("version").get<std::string>().empty()) << written.dump();
  written["code"]["version"] = "0.0.1+another";
  write_text_atomically(dir + "/config.json", written.dump(2));
  EXPECT_TRUE(train_skills(maze_data(), config, dir).from_cache);
  // And the file still reads as a training config.
  EXPECT_EQ(skill_training_config_from_json(read_text_file(dir + "/config.json"), "config.json").steps, 4);
}

TEST(SkillTrainer, NonFiniteLossStopsWithTheStepAndKeepsTheLastCheckpoint) {
  set_torch_threads(1);
  auto config = small_config();
  config.steps = 12;
  const std::string dir = fresh_dir("nan");
  TrainingHooks hooks;
  hooks.nan_at_step = 7;
  try {
    train_skills(maze_data(), config, dir, "", hooks);
    FAIL() << "expected a NaN stop";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("step 7"), std::string::npos) << message;
    EXPECT_NE(message.find("'rec'"), std::string::npos) << message;
    EXPECT_NE(message.find("NaN"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(fs::path(dir) / "model.pt"));
  ASSERT_TRUE(fs::exists(fs::path(dir) / "checkpoint.pt"));
  {
    SkillModelConfig m = config.model;
    m.state_dim = 4;
    m.action_dim = 2;
    SkillModel model(m);
    RAdam opt(model->parameters());
    EXPECT_EQ(load_checkpoint(dir + "/checkpoint.pt", *model, opt).step, 5);
    EXPECT_TRUE(all_finite(*model));
  }
  // Without the fault the run resumes from step 5 and finishes.
  const auto result = train_skills(maze_data(), config, dir);
  EXPECT_EQ(result.steps, 12);
}

// ---- fine-tuning ----

// Fine-tuning settings over `pretraining`'s: batch 32 for `epochs` passes; the model config is
// left empty, as train_skills replaces it by the pretrained model's.
// The small model pretrained for 10 steps on the maze data, the fine-tuning tests' start.
TrainingResult pretrain_small(const std::string& dir) {
  auto config = small_config();
  config.steps = 10;
  return train_skills(maze_data(), config, dir);
}

SkillTrainingConfig finetune_config(SkillTrainingConfig pretraining, double epochs) {
  pretraining.model = SkillModelConfig{};
  pretraining.batch_size = 32;
  pretraining.epochs = epochs;
  return pretraining;
}

TEST(SkillTrainer, FinetuningTheInverseLeavesEncoderAndDecoderUnchanged) {
  const std::string inv = fresh_dir("ft_inverse"), all = fresh_dir("ft_all");
  const auto pretrained = pretrain_small(fresh_dir("pretrain"));

  auto ft = finetune_config(small_config(), 0.5);
  ft.finetune = "inverse";
  const auto inverse_only = train_skills(maze_demos(), ft, inv, pretrained.model_path);
  EXPECT_GE(inverse_only.steps, 1);
  const auto before = load_skill_model(pretrained.model_path);
  const auto after = load_skill_model(inverse_only.model_path);
  expect_same_tensors(*before->encoder, *after->encoder);
  expect_same_tensors(*before->decoder, *after->decoder);
  bool inverse_changed = false;
  const auto pb = before->inverse->named_parameters(), pa = after->inverse->named_parameters();
  for (const auto& item : pb) inverse_changed |= !torch::equal(item.value(), pa[item.key()]);
  EXPECT_TRUE(inverse_changed);
  EXPECT_EQ(read_skill_model_info(inverse_only.model_path).model.encoder_hidden, 32);

  // "all" trains the decoder too; epochs resolve to ceil(E * windows / batch) steps.
  ft.finetune = "all";
  ft.epochs = 1;
  const auto everything = train_skills(maze_demos(), ft, all, pretrained.model_path);
  const auto cfg = skill_training_config_from_json(read_text_file(all + "/config.json"), "config.json");
  const auto windows = nlohmann::json::parse(read_text_file(all + "/config.json"))["inputs"]["train_windows"].get<int64_t>();
  EXPECT_EQ(everything.steps, (windows + 31) / 32);
  EXPECT_EQ(cfg.steps, everything.steps);
  const auto tuned = load_skill_model(everything.model_path);
  EXPECT_FALSE(torch::equal(before->decoder->parameters()[0], tuned->decoder->parameters()[0]));
  EXPECT_FALSE(tuned->is_training());
}

TEST(SkillTrainer, FinetuningWithFrozenNormStatisticsKeepsThemAndTrainsTheWeights) {
  const std::string frozen = fresh_dir("ft_frozen_norm"), free = fresh_dir("ft_free_norm");
  const auto pretrained = pretrain_small(fresh_dir("pretrain_norm"));
  auto ft = finetune_config(small_config(), 1);
  ft.freeze_norm_statistics = true;
  const auto with_frozen = train_skills(maze_demos(), ft, frozen, pretrained.model_path);
  ft.freeze_norm_statistics = false;
  const auto with_free = train_skills(maze_demos(), ft, free, pretrained.model_path);

  const auto before = load_skill_model(pretrained.model_path);
  const auto after_frozen = load_skill_model(with_frozen.model_path);
  const auto after_free = load_skill_model(with_free.model_path);
  const auto buffers = before->named_buffers(), frozen_buffers = after_frozen->named_buffers(),
             free_buffers = after_free->named_buffers();
  ASSERT_GT(buffers.size(), 0u);
  bool free_moved = false;
  for (const auto& item : buffers) {
    EXPECT_TRUE(torch::equal(item.value(), frozen_buffers[item.key()])) << item.key();
    free_moved |= !torch::equal(item.value(), free_buffers[item.key()]);
  }
  EXPECT_TRUE(free_moved);  // the default fine-tuning updates them: the comparison above can fail
  EXPECT_FALSE(torch::equal(before->decoder->parameters()[0], after_frozen->decoder->parameters()[0]));
  EXPECT_TRUE(skill_training_config_from_json(read_text_file(frozen + "/config.json"), "config.json").freeze_norm_statistics);
  EXPECT_EQ(read_text_file(free + "/config.json").find("freeze_norm_statistics"), std::string::npos);
}

TEST(SkillTrainer, ReconstructionLossFallsOnASmallDataset) {
  auto config = small_config();
  config.steps = 1000;
  config.batch_size = 64;
  config.log_every = 50;
  config.checkpoint_every = 1000;
  const std::string dir = fresh_dir("falls");
  const auto result = train_skills(maze_data(), config, dir);
  const auto log = read_log(dir);
  const double first = log.front()["rec"].get<double>();
  const double last = result.final_metrics.at("rec");
  // Measured: about 0.78 over the first 50 steps, 0.15 after 1000 (batch 64, hidden 32).
  EXPECT_LT(last, 0.3 * first) << "first " << first << ", last " << last;
  EXPECT_LT(last, 0.2) << "first " << first << ", last " << last;
}

// ---- config JSON ----

TEST(TrainingConfig, SkillConfigJsonRoundTrips) {
  SkillTrainingConfig c = SkillTrainingConfig::kitchen_preset();
  c.model.prior_loss = PriorLoss::AnalyticKl;
  c.model.with_state_prior = true;
  c.model.beta = 1.0 / 3.0;
  c.horizon = 7;
  c.steps = 1234;
  c.epochs = 2.5;
  c.optimizer = "adam";
  c.learning_rate = 3e-4;
  c.seed = 18446744073709551615ULL;
  c.validation_fraction = 0.05;
  c.threads = 2;
  c.finetune = "inverse";
  c.progress = false;
  const std::string text = to_json(c);
  const auto back = skill_training_config_from_json(text, "c.json");
  EXPECT_EQ(to_json(back), text);
  EXPECT_EQ(back.model.beta, 1.0 / 3.0);
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.sampling, WindowSampling::UniformEpisode);
  EXPECT_EQ(back.model.prior_loss, PriorLoss::AnalyticKl);
  EXPECT_EQ(back.model.decoder_blocks, 5);
  // A partial file overlays the base; "inputs" (written into config.json) is ignored.
  const auto partial = skill_training_config_from_json(R"({"steps": 7, "model": {"latent_dim": 4}, "inputs": {}})",
                                                       "p.json", c);
  EXPECT_EQ(partial.steps, 7);
  EXPECT_EQ(partial.model.latent_dim, 4);
  EXPECT_EQ(partial.optimizer, "adam");
}

TEST(TrainingConfig, RejectsUnknownKeysAndBadValuesNamingFileAndKey) {
  auto message_of = [](const std::string& text) {
    try {
      skill_training_config_from_json(text, "runs/cfg.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto expect_mentions = [&](const std::string& text, const std::string& key) {
    const auto m = message_of(text);
    EXPECT_NE(m.find("runs/cfg.json"), std::string::npos) << m;
    EXPECT_NE(m.find(key), std::string::npos) << m;
  };
  expect_mentions(R"({"stepz": 10})", "stepz");
  expect_mentions(R"({"model": {"betaa": 0.1}})", "model.betaa");
  expect_mentions(R"({"steps": "ten"})", "steps");
  expect_mentions(R"({"steps": 1.5})", "steps");
  expect_mentions(R"({"sampling": "random"})", "sampling");
  expect_mentions(R"({"model": {"prior_loss": "kl"}})", "model.prior_loss");
  expect_mentions(R"({"progress": 1})", "progress");
  expect_mentions(R"({"seed": -1})", "seed");
  expect_mentions(R"({"optimizer": "sgd"})", "optimizer");
  expect_mentions(R"({"model": 3})", "model");
  expect_mentions("{ not json", "not valid JSON");
  expect_error([] { distance_training_config_from_json(R"({"offset": "far"})", "d.json"); },
               {"d.json", "key 'offset'", "'far'", "horizon, uniform"});
  expect_error([] { distance_training_config_from_json(R"({"model": {"embed": 3}})", "d.json"); },
               {"d.json", "unknown key 'model.embed'", "embed_dim"});
}

TEST(TrainingConfig, DistanceConfigJsonRoundTrips) {
  DistanceTrainingConfig c;
  c.model.embed_dim = 16;
  c.model.hidden_layers = 3;
  c.offset = PositiveOffset::UniformUpToHorizon;
  c.demo_fraction = 0.25;
  c.steps = 77;
  c.learning_rate = 2e-3;
  const std::string text = to_json(c);
  const auto back = distance_training_config_from_json(text, "d.json");
  EXPECT_EQ(to_json(back), text);
  EXPECT_EQ(back.offset, PositiveOffset::UniformUpToHorizon);
  EXPECT_EQ(back.model.hidden_layers, 3);

  TrainingResult r;
  r.steps = 5;
  r.wall_seconds = 1.25;
  r.final_metrics = {{"rec", 0.1}, {"val_kl", 2.0}};
  r.model_path = "x/model.pt";
  const auto rb = training_result_from_json(to_json(r), "result.json");
  EXPECT_EQ(rb.steps, 5);
  EXPECT_EQ(rb.final_metrics, r.final_metrics);
  EXPECT_EQ(rb.model_path, r.model_path);
}

}  // namespace
// A gradient clip bounds the step: plain SGD (lr 1) on a loss with a gradient of norm 2000 moves the
// parameters by exactly the clip's norm; without one, by the whole gradient.
TEST(TrainingLoop, GradientClipBoundsTheStepsNorm) {
  for (const double clip : {0.0, 0.5}) {
    torch::Tensor p = torch::zeros({4}, torch::kFloat64).set_requires_grad(true);
    torch::optim::SGD sgd({p}, torch::optim::SGDOptions(1.0));
    TrainingLoopSpec spec;
    spec.what = "clip test";
    spec.grad_clip_norm = clip;
    const torch::Tensor loss = (p * 1000.0).sum();
    apply_step({{"loss", loss.item<double>()}}, 1, spec, loss, {p}, sgd);
    const double moved = p.detach().norm().item<double>();
    EXPECT_NEAR(moved, clip > 0 ? clip : 2000.0, 1e-9) << "clip " << clip;
  }
}

// The clip is written into a run's settings only when set, so older runs keep their keys, and a
// negative one is refused naming the key.
TEST(TrainingConfig, GradientClipIsWrittenOnlyWhenSet) {
  SkillTrainingConfig c;
  EXPECT_EQ(to_json(c).find("grad_clip_norm"), std::string::npos);
  c.grad_clip_norm = 10;
  EXPECT_EQ(skill_training_config_from_json(to_json(c), "c.json").grad_clip_norm, 10.0);
  expect_error([] { skill_training_config_from_json(R"({"grad_clip_norm": -1})", "bad.json"); },
               {"bad.json", "grad_clip_norm"});
}

TEST(TrainingConfig, InverseGoalDimsAreWrittenOnlyWhenSet) {
  SkillTrainingConfig c;
  EXPECT_EQ(to_json(c).find("inverse_goal_dims"), std::string::npos);
  c.model.inverse_goal_dims = 2;
  EXPECT_EQ(skill_training_config_from_json(to_json(c), "c.json").model.inverse_goal_dims, 2);
}

}  // namespace fist

namespace fist {
namespace {

// A cosine schedule sets step s's rate to lr (1 + cos(pi (s - 1) / steps)) / 2: plain SGD (rate as
// set) on a loss of gradient 1 moves the parameter by exactly that rate at each step.
TEST(TrainingLoop, CosineScheduleSetsEachStepsRate) {
  torch::Tensor p = torch::zeros({1}, torch::kFloat64).set_requires_grad(true);
  torch::optim::SGD sgd({p}, torch::optim::SGDOptions(123.0));  // overridden by the schedule
  TrainingLoopSpec spec;
  spec.what = "schedule test";
  spec.steps = 4;
  spec.cosine_lr = 0.8;
  const double expected[] = {0.8, 0.8 * (1 + std::cos(M_PI / 4)) / 2, 0.4, 0.8 * (1 + std::cos(3 * M_PI / 4)) / 2};
  for (int64_t step = 1; step <= 4; ++step) {
    const double before = p.item<double>();
    const torch::Tensor loss = p.sum();
    apply_step({{"loss", loss.item<double>()}}, step, spec, loss, {p}, sgd);
    EXPECT_NEAR(before - p.item<double>(), expected[step - 1], 1e-12) << "step " << step;
  }
}

// A killed cosine run resumes on the same schedule (the rate is a function of the step), ending with
// the uninterrupted run's parameters; its log shows the rate falling toward 0.
TEST(SkillTrainer, CosineRunResumesOnTheSameSchedule) {
  auto config = small_config();
  config.lr_schedule = "cosine";
  const std::string straight = fresh_dir("cosine_straight"), resumed = fresh_dir("cosine_resumed");
  const auto a = train_skills(maze_data(), config, straight);
  TrainingHooks kill;
  kill.stop_after_step = 13;
  train_skills(maze_data(), config, resumed, "", kill);
  const auto b = train_skills(maze_data(), config, resumed);
  expect_same_tensors(*load_skill_model(a.model_path), *load_skill_model(b.model_path));
  const auto log = read_log(straight);
  ASSERT_GE(log.size(), 2u);
  EXPECT_LT(log.back()["lr"].get<double>(), 0.01 * config.learning_rate);
  EXPECT_GT(log.front()["lr"].get<double>(), 0.9 * config.learning_rate);
}

// The schedule is written into a run's settings only when not constant (older runs keep their keys);
// an unknown one is refused naming the key and the value.
TEST(TrainingConfig, LearningRateScheduleIsWrittenOnlyWhenNotConstant) {
  SkillTrainingConfig c;
  EXPECT_EQ(to_json(c).find("lr_schedule"), std::string::npos);
  c.lr_schedule = "cosine";
  EXPECT_EQ(skill_training_config_from_json(to_json(c), "c.json").lr_schedule, "cosine");
  expect_error([] { skill_training_config_from_json(R"({"lr_schedule": "step"})", "bad.json"); },
               {"bad.json", "lr_schedule", "'step'"});
}

}  // namespace
}  // namespace fist
