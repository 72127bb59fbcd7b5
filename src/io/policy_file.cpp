#include "io/policy_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <type_traits>

#include "core/error.hpp"
#include "core/input_file.hpp"
#include "headstart/policy.hpp"
#include "io/file_system.hpp"
#include "io/h5.hpp"
#include "io/provenance.hpp"
#include "io/report.hpp"
#include "io/results_layout.hpp"
#include "learn/state_encoding.hpp"

namespace headstart::io {
namespace {

// The format's constants are the robot-side reader's (include/headstart/policy.hpp).
static_assert(kPolicyFormatVersion == policy::kFormatVersion);
static_assert(std::is_same_v<std::uint8_t, unsigned char>, "policy bytes are unsigned chars");
constexpr std::size_t kChecksumBytes = 8;

// The u32 code of a format enum (kind, encoder, Fourier set).
template <typename Enum>
constexpr std::uint32_t Code(Enum value) {
  return static_cast<std::uint32_t>(value);
}

// ---- writing -------------------------------------------------------------------------------

class ByteWriter {
 public:
  void U32(std::uint32_t value) { Unsigned(value, 4); }
  void U64(std::uint64_t value) { Unsigned(value, 8); }
  void I64(std::int64_t value) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    U64(bits);
  }
  void F64(double value) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    U64(bits);
  }
  void Str(const std::string& text) {
    if (text.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw InputError("policy: a string of " + std::to_string(text.size()) + " bytes is too long");
    }
    U32(static_cast<std::uint32_t>(text.size()));
    bytes_.insert(bytes_.end(), text.begin(), text.end());
  }
  void Raw(const std::uint8_t* data, std::size_t size) {
    bytes_.insert(bytes_.end(), data, data + size);
  }
  void PatchU64(std::size_t at, std::uint64_t value) {
    for (int i = 0; i < 8; ++i)
      bytes_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(value >> (8 * i));
  }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  void Unsigned(std::uint64_t value, int count) {
    for (int i = 0; i < count; ++i) bytes_.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  std::vector<std::uint8_t> bytes_;
};

void CheckFinite(const MatX& values, const std::string& what) {
  for (Eigen::Index r = 0; r < values.rows(); ++r) {
    for (Eigen::Index c = 0; c < values.cols(); ++c) {
      if (!std::isfinite(values(r, c))) {
        throw InputError(what + "(" + std::to_string(r) + ", " + std::to_string(c) +
                         ") is not finite");
      }
    }
  }
}

std::uint32_t Count32(std::size_t count, const std::string& what) {
  if (count > std::numeric_limits<std::uint32_t>::max())
    throw InputError("policy: too many " + what);
  return static_cast<std::uint32_t>(count);
}

// Checks a policy as the farm would build it (learn's own validations plus shapes and values).
// Names a robot types in observation lines: the reader's rule (policy::NameProblem), unique.
void CheckNames(const std::vector<std::string>& names, const std::string& what) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (const char* problem = policy::NameProblem(names[i])) {
      throw InputError(
          "policy: " + what + " name '" + names[i] + "' " + problem +
          " (allowed: 1 to 256 printable ASCII characters other than space, '|' and ',')");
    }
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), names[i]) !=
        names.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw InputError("policy: " + what + " name '" + names[i] + "' is used twice");
    }
  }
}

void ValidatePolicy(const PolicyData& p) {
  if (const char* problem = policy::ProvenanceProblem(p.provenance)) {
    throw InputError(std::string("policy: provenance ") + problem);
  }
  for (const auto& [label, text] : {std::pair<const char*, const std::string*>{"robot", &p.robot},
                                    {"task", &p.task},
                                    {"job id", &p.job}}) {
    if (const char* problem = policy::LabelProblem(*text))
      throw InputError(std::string("policy: ") + label + " " + problem);
  }
  if (p.actions.empty()) throw InputError("policy: needs at least one action");
  if (p.actions.size() > policy::kMaxActions) {
    throw InputError("policy: " + std::to_string(p.actions.size()) + " actions, at most " +
                     std::to_string(policy::kMaxActions));
  }
  CheckNames(p.actions, "action");
  const learn::ParsedEncoding& e = p.encoding;
  const std::size_t dims = p.kind == PolicyData::Kind::kTabular ? e.bins.size() : e.squashes.size();
  if (dims == 0) throw InputError("policy: the state encoding has no dimension of the right kind");
  if ((p.kind == PolicyData::Kind::kTabular ? e.squashes.size() : e.bins.size()) != 0) {
    throw InputError(
        std::string("policy: a ") + (p.kind == PolicyData::Kind::kTabular ? "tabular" : "Fourier") +
        " policy needs " + (p.kind == PolicyData::Kind::kTabular ? "bins" : "sigmoid/growth") +
        " encoders only");
  }
  if (e.names.size() != dims) {
    throw InputError("policy: " + std::to_string(e.names.size()) + " dimension names for " +
                     std::to_string(dims) + " dimensions");
  }
  if (dims > policy::kMaxDimensions) {
    throw InputError("policy: " + std::to_string(dims) + " state dimensions, at most " +
                     std::to_string(policy::kMaxDimensions));
  }
  CheckNames(e.names, "dimension");
  const auto actions = static_cast<Eigen::Index>(p.actions.size());
  if (p.kind == PolicyData::Kind::kTabular) {
    const learn::TabularEncoding encoding(e.bins);
    if (p.q.rows() != encoding.states() || p.q.cols() != actions) {
      throw InputError("policy: Q table is " + std::to_string(p.q.rows()) + " x " +
                       std::to_string(p.q.cols()) + ", the encoding and actions need " +
                       std::to_string(encoding.states()) + " x " + std::to_string(actions));
    }
    CheckFinite(p.q, "policy: Q");
    if (p.visits.size() != static_cast<std::size_t>(encoding.states())) {
      throw InputError("policy: " + std::to_string(p.visits.size()) + " visit counts for " +
                       std::to_string(encoding.states()) + " states");
    }
    for (const std::int64_t v : p.visits) {
      if (v < 0) throw InputError("policy: negative visit count");
    }
  } else {
    for (const auto& s : e.squashes) s.Validate();
    const learn::FourierBasis basis(static_cast<int>(dims), p.order, p.tau, p.basis);
    if (p.weights.rows() != actions || p.weights.cols() != basis.size()) {
      throw InputError("policy: Fourier weights are " + std::to_string(p.weights.rows()) + " x " +
                       std::to_string(p.weights.cols()) + ", the actions and basis need " +
                       std::to_string(actions) + " x " + std::to_string(basis.size()));
    }
    CheckFinite(p.weights, "policy: weight");
  }
}

// ---- inspecting --------------------------------------------------------------------------

std::string Hex(std::uint64_t value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "0x%016llx", static_cast<unsigned long long>(value));
  return buffer;
}

// ---- file system ---------------------------------------------------------------------------

// Sized before it is read: only a regular file of at most policy::kMaxFileBytes.
std::vector<std::uint8_t> ReadBytes(const std::string& path) {
  const std::string bytes = ReadInputFile(path, policy::kMaxFileBytes, "policy file");
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

// ---- results.h5 ----------------------------------------------------------------------------

bool HasAttribute(const H5File& file, const std::string& object, const std::string& name) {
  const auto names = file.AttributeNames(object);
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string StringAttribute(const H5File& file, const std::string& object,
                            const std::string& name) {
  const AttributeValue value = file.GetAttribute(object, name);
  if (const auto* text = std::get_if<std::string>(&value)) return *text;
  throw InputError(file.path() + ": " + object + " attribute " + name + " is not a string");
}

std::string OptionalString(const H5File& file, const std::string& object, const std::string& name) {
  return HasAttribute(file, object, name) ? StringAttribute(file, object, name) : std::string();
}

double NumberAttribute(const H5File& file, const std::string& object, const std::string& name) {
  const AttributeValue value = file.GetAttribute(object, name);
  if (const auto* number = std::get_if<double>(&value)) return *number;
  if (const auto* integer = std::get_if<std::int64_t>(&value)) return static_cast<double>(*integer);
  throw InputError(file.path() + ": " + object + " attribute " + name + " is not a number");
}

std::vector<std::string> SplitActions(const std::string& text, const std::string& where) {
  std::vector<std::string> names;
  std::stringstream in(text);
  for (std::string name; std::getline(in, name, ',');) {
    const auto first = name.find_first_not_of(" \t");
    const auto last = name.find_last_not_of(" \t");
    name = first == std::string::npos ? std::string() : name.substr(first, last - first + 1);
    if (name.empty()) throw InputError(where + ": empty action name in '" + text + "'");
    names.push_back(name);
  }
  if (names.empty()) throw InputError(where + ": no action names");
  return names;
}

learn::ParsedEncoding ParseEncodingAt(const H5File& file, const std::string& group) {
  const std::string text = StringAttribute(file, group, layout::kStateEncodingAttribute);
  try {
    return learn::ParseEncodingText(text);
  } catch (const InputError& error) {
    throw InputError(file.path() + ": " + group + " attribute state_encoding: " + error.what());
  }
}

std::string JobList(const std::vector<std::string>& jobs) {
  constexpr std::size_t kShown = 8;
  std::string text;
  for (std::size_t i = 0; i < jobs.size() && i < kShown; ++i) text += (i ? ", " : "") + jobs[i];
  if (jobs.size() > kShown) text += ", ... (" + std::to_string(jobs.size()) + " in all)";
  return jobs.empty() ? "none" : text;
}

std::string Range(const double* values, std::size_t count) {
  if (count == 0) return "none";
  double low = values[0], high = values[0], sum = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    low = std::min(low, values[i]);
    high = std::max(high, values[i]);
    sum += values[i];
  }
  std::ostringstream out;
  out.precision(6);
  out << "min " << low << ", max " << high << ", mean " << sum / static_cast<double>(count);
  return out.str();
}

// Shortest text that reads back to the same double (as the state_encoding attribute writes it).
std::string Number(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

}  // namespace

std::uint64_t Fnv1a64(const std::uint8_t* data, std::size_t size) {
  return policy::Fnv1a64(data, size);
}

std::vector<std::uint8_t> EncodePolicy(const PolicyData& p) {
  ValidatePolicy(p);
  const bool tabular = p.kind == PolicyData::Kind::kTabular;
  ByteWriter out;
  out.Raw(reinterpret_cast<const std::uint8_t*>(policy::kMagic), sizeof policy::kMagic);
  out.U32(kPolicyFormatVersion);
  out.U32(Code(tabular ? policy::Kind::kTabular : policy::Kind::kFourier));
  out.U64(0);  // file size, patched below
  out.Str(p.robot);
  out.Str(p.task);
  out.Str(p.job);
  out.Str(p.provenance);
  out.U32(Count32(p.actions.size(), "actions"));
  for (const auto& name : p.actions) out.Str(name);
  const std::size_t dims = p.encoding.names.size();
  out.U32(Count32(dims, "dimensions"));
  for (std::size_t i = 0; i < dims; ++i) {
    out.Str(p.encoding.names[i]);
    if (tabular) {
      const learn::BinEncoder& bins = p.encoding.bins[i];
      out.U32(Code(policy::EncoderKind::kBins));
      out.U32(bins.has_not_seen_bin ? 1 : 0);
      out.U32(Count32(bins.edges.size(), "bin edges"));
      for (const double edge : bins.edges) out.F64(edge);
    } else {
      const learn::SquashEncoder& s = p.encoding.squashes[i];
      const bool sigmoid = s.kind == learn::SquashEncoder::Kind::kSigmoid;
      out.U32(Code(sigmoid ? policy::EncoderKind::kSigmoid : policy::EncoderKind::kGrowth));
      out.F64(s.tau);
      out.F64(s.a);
      if (sigmoid) out.F64(s.b);
    }
  }
  if (tabular) {
    out.U64(static_cast<std::uint64_t>(p.q.rows()));
    for (Eigen::Index s = 0; s < p.q.rows(); ++s) {
      for (Eigen::Index a = 0; a < p.q.cols(); ++a) out.F64(p.q(s, a));
    }
    for (const std::int64_t v : p.visits) out.I64(v);
  } else {
    out.U32(Code(p.basis == learn::FourierSet::kDecoupled ? policy::FourierSet::kDecoupled
                                                          : policy::FourierSet::kFull));
    out.U32(static_cast<std::uint32_t>(p.order));
    out.F64(p.tau);
    out.U64(static_cast<std::uint64_t>(p.weights.cols()));
    for (Eigen::Index a = 0; a < p.weights.rows(); ++a) {
      for (Eigen::Index f = 0; f < p.weights.cols(); ++f) out.F64(p.weights(a, f));
    }
  }
  if (out.bytes().size() + kChecksumBytes > policy::kMaxFileBytes) {
    throw InputError("policy: the file would hold " +
                     std::to_string(out.bytes().size() + kChecksumBytes) +
                     " bytes, more than a robot's reader accepts (" +
                     std::to_string(policy::kMaxFileBytes) + ")");
  }
  out.PatchU64(16, static_cast<std::uint64_t>(out.bytes().size() + kChecksumBytes));
  out.U64(Fnv1a64(out.bytes().data(), out.bytes().size()));
  return std::move(out.bytes());
}

// The robot-side reader is the format's specification: decode through it, then convert to the
// farm's classes. It validates everything the farm would (counts, finiteness, encoders, state and
// feature limits), so the conversion below cannot fail on a file it accepted.
PolicyData DecodePolicy(const std::vector<std::uint8_t>& bytes, const std::string& source) {
  const policy::Policy read = [&] {
    try {
      return policy::Policy::FromBytes(bytes, source);
    } catch (const policy::PolicyError& error) {
      throw InputError(error.what());  // the reader's messages already name the source
    }
  }();
  PolicyData p;
  const bool tabular = read.kind() == policy::Kind::kTabular;
  p.kind = tabular ? PolicyData::Kind::kTabular : PolicyData::Kind::kFourier;
  p.robot = read.robot();
  p.task = read.task();
  p.job = read.job();
  p.provenance = read.provenance();
  p.format_version = read.version();
  p.actions = read.actions();
  for (const policy::Dimension& d : read.dimensions()) {
    p.encoding.names.push_back(d.name);
    if (d.kind == policy::EncoderKind::kBins) {
      learn::BinEncoder bins;
      bins.edges = d.edges;
      bins.has_not_seen_bin = d.has_not_seen_bin;
      p.encoding.bins.push_back(std::move(bins));
    } else {
      learn::SquashEncoder s;
      const bool sigmoid = d.kind == policy::EncoderKind::kSigmoid;
      s.kind = sigmoid ? learn::SquashEncoder::Kind::kSigmoid : learn::SquashEncoder::Kind::kGrowth;
      s.tau = d.tau;
      s.a = d.a;
      if (sigmoid) s.b = d.b;
      p.encoding.squashes.push_back(s);
    }
  }
  const auto actions = static_cast<Eigen::Index>(p.actions.size());
  const std::vector<double>& values = read.values();
  if (tabular) {
    const auto states = static_cast<Eigen::Index>(read.states());
    p.q.resize(states, actions);
    for (Eigen::Index s = 0; s < states; ++s) {
      for (Eigen::Index a = 0; a < actions; ++a)
        p.q(s, a) = values[static_cast<std::size_t>(s * actions + a)];
    }
    p.visits = read.visits();
  } else {
    if (read.order() < 1) {  // an order beyond int: the reader's u32 does not fit learn's int
      throw InputError(source + ": Fourier order is out of range");
    }
    p.basis = read.fourier_set() == policy::FourierSet::kDecoupled ? learn::FourierSet::kDecoupled
                                                                   : learn::FourierSet::kFull;
    p.order = read.order();
    p.tau = read.tau();
    const auto features = static_cast<Eigen::Index>(read.features());
    p.weights.resize(actions, features);
    for (Eigen::Index a = 0; a < actions; ++a) {
      for (Eigen::Index f = 0; f < features; ++f)
        p.weights(a, f) = values[static_cast<std::size_t>(a * features + f)];
    }
  }
  return p;
}

bool IsPolicyFile(const std::string& path) {
  // Only a regular file is opened: a pipe would block the open until a writer came.
  std::error_code ignored;
  if (!std::filesystem::is_regular_file(path, ignored)) return false;
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> head{};
  if (!in.read(head.data(), static_cast<std::streamsize>(head.size()))) return false;
  return std::equal(std::begin(policy::kMagic), std::end(policy::kMagic), head.begin());
}

PolicyData ReadPolicyFile(const std::string& path) { return DecodePolicy(ReadBytes(path), path); }

void WritePolicyFile(const std::string& path, const PolicyData& policy) {
  const std::vector<std::uint8_t> bytes = EncodePolicy(policy);
  WriteFileBytesAtomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "policy",
      [&](const std::string& temp) {
        // Reading back proves the bytes on disk are a valid policy, whatever the writes reported.
        const std::vector<std::uint8_t> check = ReadBytes(temp);
        if (check != bytes)
          throw InternalError(path + ": " + temp + " does not read back as written");
        DecodePolicy(check, temp);
      });
}

PolicyData PolicyFromResults(const std::string& results_path, const std::string& job) {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  RequireResultsFile(file);
  const std::vector<std::string> jobs = file.Children("/jobs");
  const std::string group = "/jobs/" + job;
  if (job.empty() || job.find('/') != std::string::npos || job == "." || job == ".." ||
      std::find(jobs.begin(), jobs.end(), job) == jobs.end() || !file.IsGroup(group)) {
    throw InputError(results_path + ": no job '" + job + "'; jobs in this file: " + JobList(jobs));
  }
  PolicyData p;
  p.job = job;
  p.provenance = ProvenanceText(ReadProvenance(file));
  p.task = OptionalString(file, group, "task");
  p.robot = OptionalString(file, group, "robot");
  const std::string where = results_path + ": " + group;
  const std::string q_group = group + "/" + layout::kQGroup,
                    fourier_group = group + "/" + layout::kFourierGroup;
  const bool has_q = file.IsGroup(q_group);
  const bool has_fourier = file.IsGroup(fourier_group);
  if (has_q && has_fourier)
    throw InputError(where + " holds both q and fourier values; cannot tell which to export");
  if (!has_q && !has_fourier) {
    const std::string agent = OptionalString(file, group, "agent");
    const std::string not_exportable = OptionalString(file, group, "not_exportable");
    if (!not_exportable.empty()) {
      throw InputError("job '" + job + "' in " + results_path + " cannot be exported" +
                       (agent.empty() ? "" : " (agent " + agent + ")") + ": " + not_exportable);
    }
    std::string holds;
    for (const auto& child : file.Children(group)) holds += (holds.empty() ? "" : ", ") + child;
    throw InputError("job '" + job + "' in " + results_path +
                     " has no learned values to export (no q or fourier group" +
                     (agent.empty() ? "" : "; agent " + agent) +
                     "); it holds: " + (holds.empty() ? "nothing" : holds));
  }
  const std::string values = has_q ? q_group : fourier_group;
  p.actions = SplitActions(StringAttribute(file, values, layout::kActionsAttribute),
                           where + (has_q ? "/q" : "/fourier") + " attribute actions");
  p.encoding = ParseEncodingAt(file, values);
  const auto actions = static_cast<Eigen::Index>(p.actions.size());
  if (has_q) {
    p.kind = PolicyData::Kind::kTabular;
    if (!p.encoding.tabular())
      throw InputError(where + "/q: state_encoding has no bins lines (a tabular Q needs bins)");
    if (HasAttribute(file, values, layout::kRobotAttribute))
      p.robot = StringAttribute(file, values, layout::kRobotAttribute);
    p.q = file.ReadMatrix(values + "/" + layout::kQValuesName);
    p.visits = file.ReadInts(values + "/" + layout::kQVisitsName);
    const learn::TabularEncoding encoding(p.encoding.bins);
    if (p.q.rows() != encoding.states() || p.q.cols() != actions) {
      throw InputError(where + "/q/q is " + std::to_string(p.q.rows()) + " x " +
                       std::to_string(p.q.cols()) + ", but the state encoding has " +
                       std::to_string(encoding.states()) + " states and there are " +
                       std::to_string(actions) + " actions");
    }
    if (p.visits.size() != static_cast<std::size_t>(encoding.states())) {
      throw InputError(where + "/q/visits has " + std::to_string(p.visits.size()) +
                       " entries for " + std::to_string(encoding.states()) + " states");
    }
  } else {
    p.kind = PolicyData::Kind::kFourier;
    if (p.encoding.tabular()) {
      throw InputError(
          where + "/fourier: state_encoding has bins lines (a Fourier basis needs sigmoid/growth)");
    }
    p.tau = NumberAttribute(file, values, "tau");
    const double order = NumberAttribute(file, values, "order");
    if (!(order >= 1.0 && order <= 1e6) || order != std::floor(order)) {
      throw InputError(where + "/fourier attribute order must be a whole number >= 1, got " +
                       Number(order));
    }
    p.order = static_cast<int>(order);
    const std::string set = StringAttribute(file, values, "basis");
    if (set != "decoupled" && set != "full") {
      throw InputError(where + "/fourier attribute basis is '" + set +
                       "': allowed decoupled, full");
    }
    p.basis = set == "decoupled" ? learn::FourierSet::kDecoupled : learn::FourierSet::kFull;
    const auto dims = static_cast<int>(p.encoding.squashes.size());
    const learn::FourierBasis basis = [&] {
      try {
        return learn::FourierBasis(dims, p.order, p.tau, p.basis);
      } catch (const InputError& error) {
        throw InputError(where + "/fourier: " + error.what());
      }
    }();
    p.weights = file.ReadMatrix(values + "/" + layout::kFourierWeightsName);
    const MatX coefficients = file.ReadMatrix(values + "/" + layout::kFourierCoefficientsName);
    if (coefficients.rows() != basis.size() || coefficients.cols() != dims ||
        coefficients != basis.coefficients()) {
      throw InputError(where + "/fourier/coefficients (" + std::to_string(coefficients.rows()) +
                       " x " + std::to_string(coefficients.cols()) + ") are not the " + set +
                       " basis of order " + std::to_string(p.order) + " in " +
                       std::to_string(dims) + " dimensions (" + std::to_string(basis.size()) +
                       " x " + std::to_string(dims) +
                       "), the only coefficient sets a policy file can describe");
    }
    if (p.weights.rows() != actions || p.weights.cols() != basis.size()) {
      throw InputError(where + "/fourier/weights is " + std::to_string(p.weights.rows()) + " x " +
                       std::to_string(p.weights.cols()) + ", expected " + std::to_string(actions) +
                       " actions x " + std::to_string(basis.size()) + " features");
    }
  }
  try {
    ValidatePolicy(p);
  } catch (const InputError& error) {
    throw InputError(where + ": " + error.what());
  }
  return p;
}

void ExportPolicy(const std::string& results_path, const std::string& job,
                  const std::string& out_path) {
  std::error_code ec;
  if (std::filesystem::exists(out_path, ec) &&
      std::filesystem::equivalent(results_path, out_path, ec)) {
    throw InputError(out_path + ": is the results file itself; choose another --out");
  }
  WritePolicyFile(out_path, PolicyFromResults(results_path, job));
}

// Agents whose exported values are not what they acted by in the farm, and what they acted by:
// a robot acting greedily on the file plays another policy than the one the report scored.
std::string ActedByNote(const std::string& task, const std::string& agent) {
  const bool duel = task == "duel";
  if (task != "dribble" && !duel) return "";
  if (agent == "imitative" || (duel && agent == "imitative_vs_scratch")) {
    return "its own Q; in the farm it acted by lambda Q + (1 - lambda) Qhat of its expert, so "
           "greedy actions on this Q differ where the expert kept weight" +
           std::string(duel ? "" : " (expert_weight_final in the report)");
  }
  if (agent == "fsm") {
    return std::string("the FSM expert's Qhat (") +
           (duel ? "off-policy, as the duel always learns it" : "dribble.fsm_values") +
           "); in the farm the hand-coded FSM acted, and greedy actions on these values are not "
           "the FSM's";
  }
  return "";
}

std::string ActedByNoteOfJob(const std::string& results_path, const std::string& job) {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  const std::string group = "/jobs/" + job;
  return file.IsGroup(group) ? ActedByNote(OptionalString(file, group, "task"),
                                           OptionalString(file, group, "agent"))
                             : "";
}

std::string ExportableJobsText(const std::string& results_path) {
  const H5File file(results_path, H5File::Mode::kReadOnly);
  RequireResultsFile(file);
  std::ostringstream out;
  std::size_t count = 0;
  for (const std::string& job : file.Children("/jobs")) {
    const std::string group = "/jobs/" + job;
    if (!file.IsGroup(group)) continue;
    const std::string agent = OptionalString(file, group, "agent");
    if (file.IsGroup(group + "/" + layout::kQGroup) &&
        file.Exists(group + "/" + layout::kQValues)) {
      const MatX q = file.ReadMatrix(group + "/" + layout::kQValues);
      out << "    " << job << ": tabular Q, " << q.rows() << " states x " << q.cols() << " actions"
          << (agent.empty() ? "" : " (agent " + agent + ")") << "\n";
      if (const std::string note = ActedByNote(OptionalString(file, group, "task"), agent);
          !note.empty())
        out << "      note: " << note << "\n";
      ++count;
    } else if (file.IsGroup(group + "/" + layout::kFourierGroup) &&
               file.Exists(group + "/" + layout::kFourierWeights)) {
      const MatX w = file.ReadMatrix(group + "/" + layout::kFourierWeights);
      out << "    " << job << ": Fourier linear Q, " << w.rows() << " actions x " << w.cols()
          << " features" << (agent.empty() ? "" : " (agent " + agent + ")") << "\n";
      ++count;
    }
  }
  if (count == 0) return "  exportable policies: none (no job holds q or fourier values)\n";
  return "  exportable policies (headstart export " + results_path +
         " --job ID --out FILE.policy):\n" + out.str();
}

std::string InspectPolicyText(const std::string& path) {
  const std::vector<std::uint8_t> bytes = ReadBytes(path);
  const PolicyData p = DecodePolicy(bytes, path);
  const bool tabular = p.kind == PolicyData::Kind::kTabular;
  std::ostringstream out;
  out << path << ": headstart policy, format version " << p.format_version << ", " << bytes.size()
      << " bytes, checksum " << Hex(Fnv1a64(bytes.data(), bytes.size() - kChecksumBytes))
      << " (valid)\n";
  out << "  kind: " << (tabular ? "tabular Q with visit counts" : "Fourier linear Q") << "\n";
  out << "  robot: " << (p.robot.empty() ? "-" : p.robot)
      << ", task: " << (p.task.empty() ? "-" : p.task) << ", job: " << (p.job.empty() ? "-" : p.job)
      << "\n";
  out << "  actions (" << p.actions.size() << "):";
  for (const auto& name : p.actions) out << " " << name;
  out << "\n";
  const std::size_t dims = p.encoding.names.size();
  out << "  state: " << dims << " raw values, in this order\n";
  for (std::size_t i = 0; i < dims; ++i) {
    out << "    " << p.encoding.names[i] << ": ";
    if (tabular) {
      const learn::BinEncoder& bins = p.encoding.bins[i];
      out << bins.Bins() << " bins, edges";
      for (const double edge : bins.edges) out << " " << Number(edge);
      if (bins.has_not_seen_bin) out << ", NaN = not seen";
    } else {
      const learn::SquashEncoder& s = p.encoding.squashes[i];
      if (s.kind == learn::SquashEncoder::Kind::kSigmoid) {
        out << "sigmoid tau / (1 + exp(-a (x - b))), tau " << Number(s.tau) << ", a " << Number(s.a)
            << ", b " << Number(s.b);
      } else {
        out << "growth tau (1 - exp(-a max(x, 0))), tau " << Number(s.tau) << ", a " << Number(s.a);
      }
    }
    out << "\n";
  }
  if (tabular) {
    std::int64_t total = 0;
    std::size_t visited = 0;
    for (const std::int64_t v : p.visits) {
      total += v;
      visited += v > 0 ? 1 : 0;
    }
    out << "  table: " << p.q.rows() << " states x " << p.q.cols() << " actions; Q "
        << Range(p.q.data(), static_cast<std::size_t>(p.q.size())) << "\n";
    out << "  visits: " << visited << " of " << p.visits.size() << " states visited, " << total
        << " in all\n";
  } else {
    out << "  basis: " << (p.basis == learn::FourierSet::kDecoupled ? "decoupled" : "full")
        << ", order " << p.order << ", tau " << Number(p.tau) << ", " << p.weights.cols()
        << " features\n";
    out << "  weights: " << p.weights.rows() << " actions x " << p.weights.cols() << " features; "
        << Range(p.weights.data(), static_cast<std::size_t>(p.weights.size())) << "\n";
  }
  if (p.format_version < 2) {
    out << "  provenance: none (format version 1 files do not record it)\n";
  } else if (p.provenance.empty()) {
    out << "  provenance: none (the results file it came from recorded none)\n";
  } else {
    out << "  provenance of the run that learned it:\n";
    std::istringstream lines(p.provenance);
    for (std::string line; std::getline(lines, line);) out << "    " << line << "\n";
  }
  return out.str();
}

}  // namespace headstart::io
