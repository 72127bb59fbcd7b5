// Python classes TaskEnv and VectorTaskEnv of headstart._headstart (wrapped by headstart/envs.py).

#include "python/env_bindings.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/error.hpp"
#include "python/task_env.hpp"
#include "python/vector_env.hpp"
#include "tasks/snapshot.hpp"

namespace py = pybind11;

namespace headstart::python {

namespace {

[[noreturn]] void Raise(const UsageError& error) {
  if (error.kind == UsageError::Kind::kUnknownName)
    throw py::key_error(PythonMessage(error.message));
  throw py::value_error(PythonMessage(error.message));
}

// Envs that some thread is resetting or stepping with the GIL released. Read and changed only with
// the GIL held, so it needs no lock of its own.
std::unordered_set<const void*>& BusyEnvs() {
  static std::unordered_set<const void*> busy;
  return busy;
}

// A second thread on one env (its worlds are not made to be shared) is refused, not a crash.
void RequireIdle(const void* env) {
  if (BusyEnvs().count(env)) {
    throw py::value_error(
        "this env is being reset or stepped by another thread; give each thread an env of its "
        "own (or one VectorEnv with threads=N)");
  }
}

// Runs `f` with the GIL released and the env marked busy. The GIL is taken back in the body, not
// in a destructor as a scoped release does: at interpreter exit a daemon thread still stepping is
// ended there by a forced unwind, which a noexcept destructor would turn into abort.
template <typename F>
void WithoutGil(const void* env, F&& f) {
  RequireIdle(env);
  BusyEnvs().insert(env);
  PyThreadState* state = PyEval_SaveThread();
  try {
    f();
  } catch (...) {
    PyEval_RestoreThread(state);
    BusyEnvs().erase(env);
    throw;
  }
  PyEval_RestoreThread(state);
  BusyEnvs().erase(env);
}

// Runs `f`, turning the project's errors into Python's: UsageError and InputError (the config,
// an episode that cannot be made) are the caller's; anything else stays a RuntimeError.
template <typename F>
auto Guard(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const UsageError& error) {
    Raise(error);
  } catch (const InputError& error) {
    throw py::value_error(PythonMessage(error.what()));
  }
}

EnvSource Source(const std::string& task, const std::vector<std::string>& files,
                 const std::vector<std::pair<std::string, std::string>>& overrides,
                 const std::string& job) {
  auto config = LoadFarmConfig(files, overrides);
  return Guard([&] { return FindEnvSource(config, task, job); });
}

py::array_t<double> Array(const VecX& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

py::array_t<bool> Mask(const learn::ActionMask& allowed, std::size_t actions) {
  py::array_t<bool> out(static_cast<py::ssize_t>(actions));
  bool* flags = out.mutable_data();
  for (std::size_t a = 0; a < actions; ++a) flags[a] = allowed.empty() || allowed[a];
  return out;
}

py::dict RecordDict(const tasks::EpisodeRecord& r) {
  py::dict d;
  d["episode"] = r.episode;
  d["phase"] = r.phase;
  d["decisions"] = r.decisions;
  d["return"] = r.return_value;
  d["mean_reward"] = r.mean_reward;
  d["final_reward"] = r.final_reward;
  d["goals"] = r.goals;
  d["sim_seconds"] = r.sim_seconds;
  py::list measurements;
  for (const auto& [name, value] : r.measurements) measurements.append(py::make_tuple(name, value));
  d["measurements"] = measurements;
  return d;
}

py::array_t<double> Matrix(const double* data, py::ssize_t rows, py::ssize_t cols) {
  py::array_t<double> out({rows, cols});
  // Eigen stores column-major; numpy rows are rows.
  for (py::ssize_t r = 0; r < rows; ++r) {
    for (py::ssize_t c = 0; c < cols; ++c) out.mutable_at(r, c) = data[c * rows + r];
  }
  return out;
}

py::dict SnapshotDict(const tasks::Env& env) {
  tasks::Snapshot s;
  env.FillSnapshot(s);
  py::dict d;
  d["run_seed"] = s.key.run_seed;
  d["seed_index"] = s.key.seed_index;
  d["episode"] = s.key.episode;
  d["decision"] = s.decision;
  d["physics_steps"] = s.physics_steps;
  d["time_s"] = s.time_s;
  d["ball_position_m"] =
      py::make_tuple(s.ball_position.x(), s.ball_position.y(), s.ball_position.z());
  d["ball_velocity_mps"] = py::make_tuple(s.ball_velocity.x(), s.ball_velocity.y());
  d["terminal"] = s.terminal;
  d["truncated"] = s.truncated;
  py::list robots;
  for (const tasks::RobotSnapshot& r : s.robots) {
    py::dict robot;
    robot["id"] = r.id;
    robot["kind"] = sim::RobotName(r.kind);
    robot["team"] = r.team;
    robot["label"] = r.label;
    robot["pose"] = py::make_tuple(r.pose.x, r.pose.y, r.pose.phi);
    robot["head_pan_rad"] = r.head_pan_rad;
    robot["head_tilt_rad"] = r.head_tilt_rad;
    py::list detections;
    for (const Detection& det : r.detections) {
      py::dict one;
      one["object"] = static_cast<int>(det.object);
      one["range_m"] = det.range_m;
      one["bearing_rad"] = det.bearing_rad;
      one["side_known"] = det.side_known;
      detections.append(one);
    }
    robot["detections"] = detections;
    if (r.has_pose_belief) {
      robot["pose_mean"] = py::make_tuple(r.pose_mean.x(), r.pose_mean.y(), r.pose_mean.z());
      robot["pose_covariance"] = Matrix(r.pose_covariance.data(), 3, 3);
    }
    if (r.has_ball_belief) {
      robot["ball_mean"] =
          py::make_tuple(r.ball_mean(0), r.ball_mean(1), r.ball_mean(2), r.ball_mean(3));
      robot["ball_covariance"] = Matrix(r.ball_covariance.data(), 4, 4);
    }
    if (!r.grid_probabilities.empty()) {
      py::array_t<double> grid({r.grid_heading_bins, r.grid_cells_y, r.grid_cells_x});
      std::copy(r.grid_probabilities.begin(), r.grid_probabilities.end(), grid.mutable_data());
      robot["grid_belief"] = grid;
    }
    robot["controlled"] = r.controlled;
    robot["action"] = r.action.index;
    robot["reward"] = r.reward;
    robots.append(robot);
  }
  d["robots"] = robots;
  return d;
}

// Batched observations of every world: the tabular state index (N,) or the state (N, d).
py::object Observations(const VectorTaskEnv& v) {
  RequireIdle(&v);
  const int n = v.size();
  const tasks::EnvSpec& spec = v.env(0).spec();
  if (spec.states > 0) {
    py::array_t<std::int64_t> out(n);
    for (int i = 0; i < n; ++i) out.mutable_at(i) = v.env(i).observation().state_index;
    return out;
  }
  const auto d = static_cast<py::ssize_t>(spec.state_names.size());
  py::array_t<double> out({static_cast<py::ssize_t>(n), d});
  for (int i = 0; i < n; ++i) {
    const VecX& state = v.env(i).observation().state;
    std::copy(state.data(), state.data() + d, out.mutable_data(i, 0));
  }
  return out;
}

template <typename Env>
void CommonSpec(py::class_<Env>& c, const std::function<const TaskEnv&(const Env&)>& first) {
  c.def_property_readonly("actions", [first](const Env& e) { return first(e).spec().action_names; })
      .def_property_readonly("states", [first](const Env& e) { return first(e).spec().states; })
      .def_property_readonly("state_names",
                             [first](const Env& e) { return first(e).spec().state_names; })
      .def_property_readonly("raw_names",
                             [first](const Env& e) { return first(e).spec().raw_names; })
      .def_property_readonly("state_bounds",
                             [first](const Env& e) { return first(e).StateBounds(); })
      .def_property_readonly("job", [first](const Env& e) { return first(e).job().id; })
      .def_property_readonly("run_seed",
                             [first](const Env& e) { return first(e).default_run_seed(); })
      .def_property_readonly("seed_index",
                             [first](const Env& e) { return first(e).job().seed_index; });
}

}  // namespace

void BindEnvs(py::module_& m) {
  py::class_<TaskEnv> env(m, "TaskEnv", "One world of a farm job (use headstart.make)");
  env.def(py::init([](const std::string& task, const std::vector<std::filesystem::path>& files,
                      const std::vector<std::pair<std::string, std::string>>& overrides,
                      const std::string& job) {
            const EnvSource source = Source(task, PathStrings(files), overrides, job);
            return Guard([&] { return std::make_unique<TaskEnv>(source); });
          }),
          py::arg("task"), py::arg("files"), py::arg("overrides"), py::arg("job"));
  CommonSpec<TaskEnv>(env, [](const TaskEnv& e) -> const TaskEnv& { return e; });
  env.def(
         "reset",
         [](TaskEnv& e, std::uint64_t run_seed, std::int64_t seed_index, std::int64_t episode) {
           Guard([&] { WithoutGil(&e, [&] { e.Reset(run_seed, seed_index, episode); }); });
         },
         py::arg("run_seed"), py::arg("seed_index"), py::arg("episode"))
      .def(
          "step",
          [](TaskEnv& e, std::int64_t action) {
            return Guard([&] {
              RequireIdle(&e);
              e.CheckStep(action);
              bool terminal = false, truncated = false;
              WithoutGil(&e, [&] {
                const tasks::StepOutcome& outcome = e.Step(static_cast<int>(action));
                terminal = outcome.terminal;
                truncated = outcome.truncated;
              });
              return py::make_tuple(e.last_reward(), terminal, truncated);
            });
          },
          py::arg("action"), "One decision: (reward, terminated, truncated)")
      .def_property_readonly("done", &TaskEnv::done)
      .def_property_readonly("diverged", &TaskEnv::diverged)
      .def_property_readonly("episode", [](const TaskEnv& e) { return e.key().episode; })
      .def_property_readonly("state_index",
                             [](const TaskEnv& e) {
                               RequireIdle(&e);
                               return e.observation().state_index;
                             })
      .def_property_readonly("state",
                             [](const TaskEnv& e) {
                               RequireIdle(&e);
                               return Array(e.observation().state);
                             })
      .def_property_readonly("raw",
                             [](const TaskEnv& e) {
                               RequireIdle(&e);
                               return Array(e.observation().raw);
                             })
      .def_property_readonly("allowed",
                             [](const TaskEnv& e) {
                               RequireIdle(&e);
                               return Mask(e.observation().allowed, e.spec().action_names.size());
                             })
      .def(
          "record",
          [](TaskEnv& e) {
            RequireIdle(&e);
            return Guard([&] { return RecordDict(e.Record()); });
          },
          "The finished episode's record (the farm's episodes row without the agent's columns)")
      .def("snapshot", [](const TaskEnv& e) {
        RequireIdle(&e);
        return Guard([&] {
          if (!e.started())
            throw UsageError{UsageError::Kind::kValue,
                             "render() before reset(): call reset() first"};
          return SnapshotDict(e.env());
        });
      });

  m.def(
      "step_loop",
      [](TaskEnv& e,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& actions) {
        return Guard([&] {
          WithoutGil(&e, [&] {
            const std::int64_t* a = actions.data();
            for (py::ssize_t i = 0; i < actions.size(); ++i) {
              if (e.done()) e.Reset(e.key().run_seed, e.key().seed_index, e.key().episode + 1);
              e.Step(static_cast<int>(a[i]));
            }
          });
          return actions.size();
        });
      },
      py::arg("env"), py::arg("actions"),
      "Benchmark aid: steps a TaskEnv through `actions` in one C++ loop, starting the next "
      "episode whenever one ends (what a Python loop of Env.step and reset does)");

  py::class_<VectorTaskEnv> vec(m, "VectorTaskEnv",
                                "N worlds of a farm job (use headstart.VectorEnv)");
  vec.def(
      py::init([](const std::string& task, const std::vector<std::filesystem::path>& files,
                  const std::vector<std::pair<std::string, std::string>>& overrides,
                  const std::string& job, int num_envs, int threads) {
        const EnvSource source = Source(task, PathStrings(files), overrides, job);
        return Guard([&] { return std::make_unique<VectorTaskEnv>(source, num_envs, threads); });
      }),
      py::arg("task"), py::arg("files"), py::arg("overrides"), py::arg("job"), py::arg("num_envs"),
      py::arg("threads"));
  CommonSpec<VectorTaskEnv>(vec, [](const VectorTaskEnv& v) -> const TaskEnv& { return v.env(0); });
  vec.def("reset",
          [](VectorTaskEnv& v, std::uint64_t run_seed, std::int64_t seed_index) {
            Guard([&] { WithoutGil(&v, [&] { v.Reset(run_seed, seed_index); }); });
          })
      .def("step",
           [](VectorTaskEnv& v,
              const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& actions) {
             if (actions.ndim() != 1 || actions.shape(0) != v.size()) {
               throw py::value_error("actions: give " + std::to_string(v.size()) +
                                     " action indices");
             }
             Guard([&] { WithoutGil(&v, [&] { v.Step(actions.data()); }); });
             const auto n = static_cast<py::ssize_t>(v.size());
             py::array_t<double> rewards(n);
             py::array_t<bool> terminated(n), truncated(n);
             for (py::ssize_t i = 0; i < n; ++i) {
               rewards.mutable_at(i) = v.rewards()[static_cast<std::size_t>(i)];
               terminated.mutable_at(i) = v.terminated()[static_cast<std::size_t>(i)] != 0;
               truncated.mutable_at(i) = v.truncated()[static_cast<std::size_t>(i)] != 0;
             }
             return py::make_tuple(rewards, terminated, truncated);
           })
      .def("observations", &Observations)
      .def("allowed",
           [](const VectorTaskEnv& v) {
             RequireIdle(&v);
             const auto actions = static_cast<py::ssize_t>(v.env(0).spec().action_names.size());
             py::array_t<bool> out({static_cast<py::ssize_t>(v.size()), actions});
             for (int i = 0; i < v.size(); ++i) {
               const learn::ActionMask& allowed = v.env(i).observation().allowed;
               for (py::ssize_t a = 0; a < actions; ++a) {
                 out.mutable_at(i, a) = allowed.empty() || allowed[static_cast<std::size_t>(a)];
               }
             }
             return out;
           })
      .def("raw",
           [](const VectorTaskEnv& v) {
             RequireIdle(&v);
             const auto width = static_cast<py::ssize_t>(v.env(0).spec().raw_names.size());
             py::array_t<double> out({static_cast<py::ssize_t>(v.size()), width});
             for (int i = 0; i < v.size(); ++i) {
               const VecX& raw = v.env(i).observation().raw;
               std::copy(raw.data(), raw.data() + width, out.mutable_data(i, 0));
             }
             return out;
           })
      .def("exhausted",
           [](const VectorTaskEnv& v) {
             RequireIdle(&v);
             py::array_t<bool> out(v.size());
             for (int i = 0; i < v.size(); ++i)
               out.mutable_at(i) = v.exhausted()[static_cast<std::size_t>(i)] != 0;
             return out;
           })
      .def("episodes",
           [](const VectorTaskEnv& v) {
             RequireIdle(&v);
             py::array_t<std::int64_t> out(v.size());
             for (int i = 0; i < v.size(); ++i) out.mutable_at(i) = v.env(i).key().episode;
             return out;
           })
      .def("take_records",
           [](VectorTaskEnv& v) {
             RequireIdle(&v);
             py::list out;
             for (const auto& [world, record] : v.TakeRecords()) {
               py::dict d = RecordDict(record);
               d["world"] = world;
               out.append(d);
             }
             return out;
           })
      .def("close", [](VectorTaskEnv&) {});
}

}  // namespace headstart::python
