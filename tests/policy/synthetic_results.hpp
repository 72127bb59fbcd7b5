#pragma once
// Small synthetic results.h5 files with the layout the head and dribble jobs write (README.md,
// "Results: results.h5"), so the export tests do not depend on a real training run. The learned
// values are seeded random data held in the farm's own classes, so tests can compare a loaded
// policy with learn::TabularQ, learn::LinearQ, learn::FourierBasis and the encodings.

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "core/random.hpp"
#include "io/h5.hpp"
#include "learn/encoding_text.hpp"
#include "learn/fourier_basis.hpp"
#include "learn/linear_q.hpp"
#include "learn/state_encoding.hpp"
#include "learn/tabular_q.hpp"

namespace headstart::testing {

/// A dribble-like tabular job: ball bearing, ball distance, goal bearing with not-seen bins.
struct TabularJob {
  std::string id = "dribble-q-s0";
  std::vector<std::string> names = {"ball_bearing", "ball_distance", "goal_bearing"};
  std::vector<std::string> actions = {"walk_slow", "walk_fast", "turn_left", "turn_right", "stop"};
  learn::TabularEncoding encoding{std::vector<learn::BinEncoder>{
      {{-kPi, -0.785398, -0.261799, 0.261799, 0.785398, kPi}, true},
      {{0.0, 0.35, 1.0, 20.0}, true},
      {{-kPi, -0.698132, -0.174533, 0.174533, 0.698132, kPi}, false}}};
  learn::TabularQ table{1, 1};
};

/// A head-like Fourier job: 10 squashed dimensions (2 sigmoid, 8 growth), decoupled order 30.
struct FourierJob {
  std::string id = "head-rl-s0";
  std::vector<std::string> names = {"goal_a_distance", "goal_b_distance",  "robot_uncertainty",
                                    "ball_distance",   "ball_uncertainty", "priority_post1",
                                    "priority_post2",  "priority_post3",   "priority_post4",
                                    "priority_ball"};
  std::vector<std::string> actions = {"post1", "post2", "post3", "post4", "ball"};
  learn::ContinuousEncoding encoding;
  learn::FourierBasis basis{10, 30, 10.0};
  learn::LinearQ q{1, 1};
};

inline std::string JoinActions(const std::vector<std::string>& actions) {
  std::string text;
  for (const auto& a : actions) {
    if (!text.empty()) text += ',';
    text += a;
  }
  return text;
}

inline TabularJob MakeTabularJob(std::uint64_t seed) {
  TabularJob job;
  RandomStream random(seed);
  const int states = job.encoding.states();
  const int actions = static_cast<int>(job.actions.size());
  MatX values(states, actions);
  std::vector<std::int64_t> visits(static_cast<std::size_t>(states));
  for (int s = 0; s < states; ++s) {
    for (int a = 0; a < actions; ++a) values(s, a) = random.Normal(0.0, 2.0);
    // Some exact ties, so tie-breaking is compared too.
    if (s % 7 == 0) values(s, 3) = values(s, 1);
    if (s % 11 == 0) values.row(s).setZero();
    visits[static_cast<std::size_t>(s)] = static_cast<std::int64_t>(random.Index(50));
  }
  std::vector<std::int64_t> pairs(static_cast<std::size_t>(states * actions), 0);
  job.table = learn::TabularQ(values, visits, pairs);
  return job;
}

inline FourierJob MakeFourierJob(std::uint64_t seed,
                                 learn::FourierSet set = learn::FourierSet::kDecoupled) {
  FourierJob job;
  using K = learn::SquashEncoder::Kind;
  job.encoding.dims.push_back({K::kSigmoid, 10.0, 0.8, 4.0});
  job.encoding.dims.push_back({K::kSigmoid, 10.0, 0.8, 4.0});
  job.encoding.dims.push_back({K::kGrowth, 10.0, 0.3, 0.0});
  job.encoding.dims.push_back({K::kGrowth, 10.0, 0.5, 0.0});
  job.encoding.dims.push_back({K::kGrowth, 10.0, 2.0, 0.0});
  for (int i = 0; i < 5; ++i) job.encoding.dims.push_back({K::kGrowth, 10.0, 0.5, 0.0});
  if (set == learn::FourierSet::kFull) {
    // A full basis only for few dimensions: keep three.
    job.id = "head-full-s0";
    job.encoding.dims.resize(3);
    job.names.resize(3);
    job.basis = learn::FourierBasis(3, 4, 10.0, learn::FourierSet::kFull);
  }
  RandomStream random(seed);
  MatX weights(static_cast<Eigen::Index>(job.actions.size()), job.basis.size());
  for (Eigen::Index a = 0; a < weights.rows(); ++a) {
    for (Eigen::Index f = 0; f < weights.cols(); ++f)
      weights(a, f) = random.Normal(0.0, 1.0 / (1.0 + static_cast<double>(f)));
  }
  job.q = learn::LinearQ(weights, job.basis.step_scale());
  return job;
}

inline void WriteJobGroup(io::H5File& file, const std::string& id, const std::string& task,
                          const std::string& robot, const std::string& agent) {
  const std::string group = "/jobs/" + id;
  file.CreateGroup(group);
  file.SetAttribute(group, "task", task);
  file.SetAttribute(group, "robot", robot);
  file.SetAttribute(group, "agent", agent);
  file.SetAttribute(group, "seed_index", std::int64_t{0});
}

inline void WriteTabularJob(io::H5File& file, const TabularJob& job) {
  WriteJobGroup(file, job.id, "dribble", "robosapien", "q");
  const std::string group = "/jobs/" + job.id + "/q";
  file.WriteMatrix(group + "/q", job.table.values());
  file.WriteInts(group + "/visits", job.table.state_visits());
  file.SetAttribute(group, "state_encoding", learn::EncodingText(job.encoding, job.names));
  file.SetAttribute(group, "actions", JoinActions(job.actions));
  file.SetAttribute(group, "robot", std::string("robosapien"));
}

inline void WriteFourierJob(io::H5File& file, const FourierJob& job) {
  WriteJobGroup(file, job.id, "head_actuation", "kidsize", "rl");
  const std::string group = "/jobs/" + job.id + "/fourier";
  file.WriteMatrix(group + "/weights", job.q.weights());
  file.WriteMatrix(group + "/coefficients", job.basis.coefficients());
  file.SetAttribute(group, "tau", job.basis.tau());
  file.SetAttribute(group, "order", static_cast<std::int64_t>(job.basis.order()));
  file.SetAttribute(
      group, "basis",
      std::string(job.basis.set() == learn::FourierSet::kDecoupled ? "decoupled" : "full"));
  file.SetAttribute(group, "actions", JoinActions(job.actions));
  file.SetAttribute(group, "state_encoding", learn::EncodingText(job.encoding, job.names));
}

/// A results.h5 with the tabular job, the decoupled and full Fourier jobs and a job without values
/// ("head-uniform-s0", holding only curves).
inline void WriteSyntheticResults(const std::string& path, const TabularJob& tabular,
                                  const FourierJob& fourier, const FourierJob& full) {
  // As the farm writes results.h5: atomically, with its whole-file checksum.
  io::WriteFileAtomically(path, [&](io::H5File& file) {
    file.SetAttribute("/", "format_version", std::int64_t{1});
    file.SetAttribute("/", "seed", std::int64_t{7});
    WriteTabularJob(file, tabular);
    WriteFourierJob(file, fourier);
    WriteFourierJob(file, full);
    WriteJobGroup(file, "head-uniform-s0", "head_actuation", "kidsize", "uniform");
    file.WriteMatrix("/jobs/head-uniform-s0/curves/reward", MatX::Constant(3, 4, 0.5));
  });
}

/// Raw dribble observations: angles and distances beyond the edges, exact edges, NaN (not seen)
/// where the dimension has a not-seen bin, and infinities.
inline std::vector<std::vector<double>> TabularObservations(const TabularJob& job, int count,
                                                            std::uint64_t seed) {
  RandomStream random(seed);
  std::vector<std::vector<double>> out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int n = 0; n < count; ++n) {
    std::vector<double> raw(job.names.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const learn::BinEncoder& bins = job.encoding.encoders()[i];
      const double pick = random.Uniform();
      if (pick < 0.15 && bins.has_not_seen_bin)
        raw[i] = nan;
      else if (pick < 0.3)
        raw[i] = bins.edges[random.Index(bins.edges.size())];
      else if (pick < 0.33)
        raw[i] = random.Bernoulli(0.5) ? inf : -inf;
      else
        raw[i] = random.Uniform(bins.edges.front() - 1.0, bins.edges.back() + 1.0);
    }
    out.push_back(raw);
  }
  return out;
}

/// Raw head features: negative, small, large and infinite values, and the sigmoid centres.
inline std::vector<std::vector<double>> FourierObservations(const FourierJob& job, int count,
                                                            std::uint64_t seed) {
  RandomStream random(seed);
  std::vector<std::vector<double>> out;
  const double inf = std::numeric_limits<double>::infinity();
  for (int n = 0; n < count; ++n) {
    std::vector<double> raw(job.names.size());
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const double pick = random.Uniform();
      if (pick < 0.05)
        raw[i] = random.Bernoulli(0.5) ? inf : -inf;
      else if (pick < 0.1)
        raw[i] = job.encoding.dims[i].b;
      else if (pick < 0.2)
        raw[i] = -random.Uniform(0.0, 3.0);
      else
        raw[i] = random.Uniform(0.0, 25.0);
    }
    out.push_back(raw);
  }
  return out;
}

}  // namespace headstart::testing
