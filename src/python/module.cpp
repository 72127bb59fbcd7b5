// The extension module headstart._headstart: the robot-side policy reader, the farm's config
// resolution and (env_bindings.cpp) the farm's worlds as environments. The pure-Python package
// around it lives in src/python/headstart.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "farm/experiment.hpp"
#include "farm/scheduler.hpp"
#include "headstart/policy.hpp"
#include "io/config.hpp"
#include "io/h5.hpp"
#include "io/report.hpp"
#include "python/env_bindings.hpp"

namespace py = pybind11;
namespace hp = headstart::policy;

namespace headstart::python {

std::vector<std::string> PathStrings(const std::vector<std::filesystem::path>& paths) {
  std::vector<std::string> strings;
  strings.reserve(paths.size());
  for (const std::filesystem::path& path : paths) strings.push_back(path.string());
  return strings;
}

std::shared_ptr<const headstart::io::Config> LoadFarmConfig(
    const std::vector<std::string>& files,
    const std::vector<std::pair<std::string, std::string>>& overrides) {
  const headstart::io::ConfigSchema& schema = headstart::farm::ExperimentSchema();
  std::vector<std::string> sets;
  for (const auto& [key, value] : overrides) sets.push_back(key + "=" + value);
  try {
    return std::make_shared<const headstart::io::Config>(
        headstart::io::LoadConfig(schema, files, sets));
  } catch (const headstart::InputError& error) {
    for (const auto& [key, value] : overrides) {
      if (key.rfind("sweep.", 0) != 0 && schema.Find(key) == nullptr)
        throw py::key_error(PythonMessage(error.what()));
    }
    throw py::value_error(PythonMessage(error.what()));
  }
}

std::string PythonMessage(const std::string& message) {
  if (hp::IsUtf8(message)) return message;
  // Not UTF-8: every byte past ASCII is shown as \xNN (the message's own text is ASCII).
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (const char c : message) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x80) {
      out += c;
    } else {
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 15];
    }
  }
  return out;
}

}  // namespace headstart::python

namespace {

using headstart::python::LoadFarmConfig;
using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Flags = py::array_t<bool, py::array::c_style | py::array::forcecast>;

std::string KindName(hp::Kind kind) { return kind == hp::Kind::kTabular ? "tabular" : "fourier"; }

// Raw observations as rows: (m,) is one observation, (N, m) a batch. Returns N and m.
std::pair<py::ssize_t, py::ssize_t> Rows(const Doubles& obs, const hp::Policy& policy) {
  if (obs.ndim() == 1) return {1, obs.shape(0)};
  if (obs.ndim() == 2) return {obs.shape(0), obs.shape(1)};
  throw py::value_error(
      "policy: observations must be one row of " + std::to_string(policy.inputs()) +
      " raw values or a 2-d batch of rows, got " + std::to_string(obs.ndim()) + " dimensions");
}

std::vector<double> Row(const Doubles& obs, py::ssize_t row, py::ssize_t width) {
  const double* first = obs.data() + row * width;
  return std::vector<double>(first, first + width);
}

py::object QValues(const hp::Policy& policy, const Doubles& obs) {
  const auto [rows, width] = Rows(obs, policy);
  const py::ssize_t actions = static_cast<py::ssize_t>(policy.actions().size());
  Doubles out = obs.ndim() == 1 ? Doubles(actions) : Doubles({rows, actions});
  double* q = out.mutable_data();
  for (py::ssize_t r = 0; r < rows; ++r) {
    const std::vector<double> values = policy.QValues(Row(obs, r, width));
    std::copy(values.begin(), values.end(), q + r * actions);
  }
  return out;
}

py::object Greedy(const hp::Policy& policy, const Doubles& obs, const py::object& mask_object) {
  const auto [rows, width] = Rows(obs, policy);
  const py::ssize_t actions = static_cast<py::ssize_t>(policy.actions().size());
  Flags mask;
  if (!mask_object.is_none()) {
    mask = Flags::ensure(mask_object);
    if (!mask) throw py::value_error("policy: the mask must be an array of booleans");
    const bool one = mask.ndim() == 1 && mask.shape(0) == actions;
    const bool batch = mask.ndim() == 2 && mask.shape(0) == rows && mask.shape(1) == actions;
    if (!one && !(batch && obs.ndim() == 2)) {
      throw py::value_error("policy: the mask must hold one flag per action (" +
                            std::to_string(actions) + ")" +
                            (obs.ndim() == 2 ? ", or one row of them per observation" : ""));
    }
  }
  py::array_t<std::int64_t> out(rows);
  std::int64_t* best = out.mutable_data();
  std::vector<bool> allowed;
  for (py::ssize_t r = 0; r < rows; ++r) {
    if (mask) {
      const bool* flags = mask.data() + (mask.ndim() == 2 ? r * actions : 0);
      allowed.assign(flags, flags + actions);
    }
    best[r] = policy.Greedy(policy.QValues(Row(obs, r, width)), allowed);
  }
  if (obs.ndim() == 1) return py::int_(best[0]);
  return out;
}

py::dict ResolveConfig(const std::vector<std::string>& files,
                       const std::vector<std::pair<std::string, std::string>>& overrides) {
  const auto config = LoadFarmConfig(files, overrides);
  headstart::farm::ExperimentSpec experiment;
  try {
    experiment = headstart::farm::BuildExperiment(config);
  } catch (const headstart::InputError& error) {
    throw py::value_error(headstart::python::PythonMessage(error.what()));
  }
  py::dict values;
  for (const headstart::io::KeySpec& key : headstart::farm::ExperimentSchema().keys()) {
    values[py::str(key.name)] = config->GetText(key.name);
  }
  py::list jobs;
  for (const headstart::farm::JobSpec& job : experiment.jobs) {
    py::dict row;
    row["job"] = job.id;
    row["task"] = job.task;
    row["robot"] = job.robot;
    row["agent"] = job.agent;
    row["seed_index"] = job.seed_index;
    row["episodes"] = job.episodes;
    jobs.append(row);
  }
  py::dict out;
  out["values"] = values;
  out["ini"] = config->ToIni();
  out["jobs"] = jobs;
  return out;
}

}  // namespace

PYBIND11_MODULE(_headstart, m) {
  m.doc() = "headstart's C++ core: policy files, the farm's config, and its worlds as environments";
  m.attr("__version__") = HEADSTART_VERSION;
  // The largest run seed, from the config key's range (reset(seed=...) checks against it).
  m.attr("MAX_RUN_SEED") =
      static_cast<std::int64_t>(*headstart::farm::ExperimentSchema().Find("run.seed")->max);
  m.def("resolve_threads", &headstart::farm::ResolveThreadCount, py::arg("requested"),
        "The worker threads a request of 0 .. MAX_THREADS gives, as headstart run counts them "
        "(0: all cores)");
  // The most worker threads, from run.threads' range (VectorEnv checks against it).
  m.attr("MAX_THREADS") =
      static_cast<std::int64_t>(*headstart::farm::ExperimentSchema().Find("run.threads")->max);
  // A PolicyError is a ValueError; its message may quote a damaged file's bytes (PythonMessage).
  static py::exception<hp::PolicyError> policy_error(m, "PolicyError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const hp::PolicyError& error) {
      policy_error(headstart::python::PythonMessage(error.what()).c_str());
    }
  });

  m.def(
      "resolve_config",
      [](const std::vector<std::filesystem::path>& files,
         const std::vector<std::pair<std::string, std::string>>& overrides) {
        return ResolveConfig(headstart::python::PathStrings(files), overrides);
      },
      py::arg("files"), py::arg("overrides"),
      "The resolved config ({key: INI text}), its INI text and the jobs it makes, as "
      "`headstart run FILES --set KEY=VALUE...` resolves them");
  m.def(
      "config_keys",
      [] {
        py::list keys;
        for (const headstart::io::KeySpec& key : headstart::farm::ExperimentSchema().keys()) {
          py::dict row;
          static constexpr const char* kTypes[] = {"int", "double", "bool", "string"};
          row["key"] = key.name;
          row["type"] = kTypes[static_cast<int>(key.type)];
          row["default"] = key.default_value;
          row["unit"] = key.unit;
          row["help"] = key.help;
          row["min"] = key.min ? py::object(py::float_(*key.min)) : py::object(py::none());
          row["max"] = key.max ? py::object(py::float_(*key.max)) : py::object(py::none());
          row["choices"] = key.choices;
          keys.append(row);
        }
        return keys;
      },
      "Every config key the farm knows: type, default, unit, help, range, choices");

  m.def(
      "check_results_file",
      [](const std::filesystem::path& path) {
        try {
          const headstart::io::H5File file(path.string(), headstart::io::H5File::Mode::kReadOnly);
          headstart::io::RequireResultsFile(file);
        } catch (const headstart::InputError& error) {
          throw py::value_error(headstart::python::PythonMessage(error.what()));
        }
      },
      py::arg("path"),
      "Raises ValueError with the command line's message unless `path` is an undamaged results "
      "file this build reads (checksum, /jobs, format_version)");

  m.def(
      "is_unchecked_hdf5",
      [](const std::filesystem::path& path) {
        return headstart::io::IsUncheckedHdf5(path.string());
      },
      py::arg("path"),
      "True for an HDF5 file without the farm's checksum block (libhdf5 parses it unchecked and "
      "may crash on damaged metadata)");

  headstart::python::BindEnvs(m);

  py::class_<hp::Policy>(
      m, "Policy", "One exported job's values and state encoding (include/headstart/policy.hpp)")
      .def_static(
          "load", [](const std::filesystem::path& path) { return hp::Policy::Load(path.string()); },
          py::arg("path"), "Reads and validates a .policy file; raises PolicyError (a ValueError)")
      .def_property_readonly("kind", [](const hp::Policy& p) { return KindName(p.kind()); })
      .def_property_readonly("version", &hp::Policy::version)
      .def_property_readonly("robot", &hp::Policy::robot)
      .def_property_readonly("task", &hp::Policy::task)
      .def_property_readonly("job", &hp::Policy::job)
      .def_property_readonly(
          "provenance", &hp::Policy::provenance,
          "Build and inputs of the run that learned the values (empty in version 1 files)")
      .def_property_readonly("actions", &hp::Policy::actions)
      .def_property_readonly("dimensions",
                             [](const hp::Policy& p) {
                               std::vector<std::string> names;
                               for (const hp::Dimension& d : p.dimensions())
                                 names.push_back(d.name);
                               return names;
                             })
      .def_property_readonly("inputs", &hp::Policy::inputs)
      .def_property_readonly("states", &hp::Policy::states)
      .def_property_readonly("features", &hp::Policy::features)
      .def_property_readonly("order", &hp::Policy::order)
      .def_property_readonly("tau", &hp::Policy::tau)
      .def_property_readonly("values",
                             [](const hp::Policy& p) {
                               // Q [state, action] (tabular) or weights [action, feature]
                               // (fourier).
                               const py::ssize_t a = static_cast<py::ssize_t>(p.actions().size());
                               const py::ssize_t n =
                                   static_cast<py::ssize_t>(p.values().size()) / a;
                               const bool tabular = p.kind() == hp::Kind::kTabular;
                               Doubles out = tabular ? Doubles({n, a}) : Doubles({a, n});
                               std::copy(p.values().begin(), p.values().end(), out.mutable_data());
                               return out;
                             })
      .def_property_readonly(
          "visits",
          [](const hp::Policy& p) {
            py::array_t<std::int64_t> out(static_cast<py::ssize_t>(p.visits().size()));
            std::copy(p.visits().begin(), p.visits().end(), out.mutable_data());
            return out;
          })
      .def("action_index", &hp::Policy::ActionIndex, py::arg("name"),
           "Index of the action called name, or -1")
      .def(
          "state", [](const hp::Policy& p, const std::vector<double>& obs) { return p.State(obs); },
          py::arg("obs"), "The table state of one raw observation (tabular policies)")
      .def("q_values", &QValues, py::arg("obs"),
           "Q values of every action: obs (m,) gives (A,), a batch (N, m) gives (N, A); NaN = not "
           "seen")
      .def("greedy", &Greedy, py::arg("obs"), py::arg("mask") = py::none(),
           "The allowed action with the highest Q (ties: lowest index); mask holds one bool per "
           "action (None: all allowed). A batch (N, m) gives an int array")
      .def("__repr__", [](const hp::Policy& p) {
        return "<headstart.Policy " + KindName(p.kind()) + " job='" + p.job() + "' robot='" +
               p.robot() + "' task='" + p.task() +
               "' actions=" + std::to_string(p.actions().size()) +
               " inputs=" + std::to_string(p.inputs()) + ">";
      });
}
