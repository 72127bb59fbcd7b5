#include "tasks/episode_loop.hpp"

#include <string>
#include <vector>

#include "core/error.hpp"
#include "tasks/snapshot.hpp"

namespace headstart::tasks {

namespace {

// Calls f once for every distinct agent, in slot order.
template <typename F>
void ForEachAgent(std::span<AgentSlot> agents, F f) {
  for (std::size_t i = 0; i < agents.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) seen = seen || agents[j].agent == agents[i].agent;
    if (!seen) f(*agents[i].agent);
  }
}

void Record(const Env& env, const EpisodeKey& key, std::int64_t decision,
            std::span<AgentSlot> agents, const std::vector<Observation>* before,
            const std::vector<Action>* actions, Snapshot& snapshot) {
  snapshot.key = key;
  snapshot.decision = decision;
  snapshot.decision_point = true;
  snapshot.spec = &env.spec();
  env.FillSnapshot(snapshot);
  for (int i = 0; i < env.controlled(); ++i) {
    const auto a = static_cast<std::size_t>(i);
    const sim::RobotId id = env.Observe(i).robot;
    RobotSnapshot& robot = snapshot.robots[static_cast<std::size_t>(id)];
    robot.controlled = true;
    if (actions) {
      robot.action = (*actions)[a];
      robot.allowed = (*before)[a].allowed;
      robot.reward = env.outcome().rewards[a];
      robot.agent = AgentExtras{};
      agents[a].agent->Describe(robot.agent);
    }
  }
  snapshot.terminal = env.outcome().terminal;
  snapshot.truncated = env.outcome().truncated;
  env.observer()->OnSnapshot(snapshot);
}

}  // namespace

EpisodeStepper::EpisodeStepper(Env& env, const EpisodeKey& key, std::span<AgentSlot> agents,
                               bool learn)
    : env_(env), key_(key), agents_(agents), learn_(learn) {
  env_.Reset(key_);
  const int controlled = env_.controlled();
  HEADSTART_DEMAND(static_cast<int>(agents_.size()) == controlled,
                   "the episode controls " + std::to_string(controlled) + " robots, given " +
                       std::to_string(agents_.size()) + " agents");
  for (const AgentSlot& slot : agents_)
    HEADSTART_DEMAND(slot.agent != nullptr, "an agent slot is empty");
  ForEachAgent(agents_, [&](Agent& agent) { agent.BeginEpisode(key_); });

  recording_ = env_.observer() != nullptr && env_.observer()->WantsDecisions();
  snapshot_ = std::make_unique<Snapshot>();
  if (recording_) Record(env_, key_, 0, agents_, nullptr, nullptr, *snapshot_);
  before_.resize(static_cast<std::size_t>(controlled));
  actions_.resize(static_cast<std::size_t>(controlled));
}

EpisodeStepper::~EpisodeStepper() = default;

void EpisodeStepper::Step() {
  HEADSTART_DEMAND(!env_.done() && !finished_, "a decision after the episode ended");
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    before_[i] = env_.Observe(static_cast<int>(i));
    actions_[i] = agents_[i].agent->Act(before_[i], agents_[i].random);
  }
  const StepOutcome& outcome = env_.Step(actions_);
  ++decisions_;
  if (learn_ && !outcome.diverged) {
    for (std::size_t i = 0; i < actions_.size(); ++i) {
      agents_[i].agent->Learn({before_[i], actions_[i], outcome.rewards[i],
                               env_.Observe(static_cast<int>(i)), outcome.terminal,
                               outcome.truncated});
    }
  }
  if (recording_) Record(env_, key_, decisions_, agents_, &before_, &actions_, *snapshot_);
}

EpisodeRecord EpisodeStepper::Finish() {
  HEADSTART_DEMAND(env_.done() && !finished_, "Finish before the episode ended, or twice");
  finished_ = true;
  Columns columns;
  ForEachAgent(agents_, [&](Agent& agent) { agent.EndEpisode(columns); });
  return env_.Finish(columns);
}

EpisodeRecord RunEpisode(Env& env, const EpisodeKey& key, std::span<AgentSlot> agents, bool learn) {
  EpisodeStepper stepper(env, key, agents, learn);
  while (!stepper.done()) stepper.Step();
  return stepper.Finish();
}

}  // namespace headstart::tasks
