#pragma once
// headstart robot-side policy reader: C++17, header-only, standard library only.
//
// Loads a .policy file written by `headstart export`, maps raw observations to the learner's state
// exactly as the farm does (src/learn/state_encoding.hpp, src/learn/fourier_basis.hpp), and returns
// Q values and the greedy action among the allowed ones. Every problem with a file (wrong magic,
// unknown version, bad checksum, truncation, absurd counts, non-finite or degenerate values,
// invalid names or encodings) is an error whose message names the file; nothing in here has
// undefined behaviour on a hostile file.
//
// Two ways to call it:
//   - error codes (always available, also with -fno-exceptions): default-construct a Policy, then
//     `bool ok = policy.TryLoad(path, &error)` / `TryFromBytes(data, size, &error)`, and the
//     Try* queries, which write into caller buffers and never allocate unless they fail;
//   - exceptions (when the build has them): Policy::Load(path), Policy::FromBytes(...), State,
//     QValues, Greedy, ... throw headstart::policy::PolicyError with the same message.
// Memory: the file is sized before it is read (only regular files of at most kMaxFileBytes), and
// a loaded Policy holds at most the file's size plus a fixed bound (kMaxActions, kMaxDimensions,
// kMaxNameBytes); the control loop (TryState, TryQValues, TryGreedy, the pointer overloads)
// allocates nothing.
// Floating point: NaN means "not seen", so -ffast-math / -ffinite-math-only are refused (#error):
// they let the compiler assume NaN never occurs and silently change the chosen action.
//
// File format, version 2 (the same text is in src/io/policy_file.hpp, the writer). All integers are
// unsigned little-endian unless marked i64 (two's complement little-endian); f64 is an IEEE-754
// binary64 bit pattern stored little-endian; str is a u32 byte count followed by that many UTF-8
// bytes (no terminator). Offsets are in bytes. A name is 1 to 256 printable ASCII characters other
// than space, '|' and ',' (what a robot types in an observation line); names are unique within
// the actions and within the dimensions.
//
//   0   8  magic "HSPOLICY" (48 53 50 4F 4C 49 43 59)
//   8   4  u32 format version (2; version 1 files, which lack the provenance string, are read too)
//  12   4  u32 kind: 1 = tabular (Q table, dribble agents), 2 = fourier (linear Q, head agents)
//  16   8  u64 total file size in bytes, checksum included (<= 2^28)
//  24      str robot, str task, str job id (any may be empty; UTF-8 without control characters)
//          str provenance (version 2 only; may be empty): the build and inputs of the run that
//            learned the values, as "name = value" lines (git_commit, git_dirty, build_type,
//            compiler, library versions, host, ...) and "file ROLE SHA256 PATH" lines, each ending
//            in '\n'; UTF-8, at most 65536 bytes, none of them a control character other than
//            '\n'
//          u32 A actions (1 <= A <= 1024), then A str action names, in action index order
//          u32 m state dimensions (1 <= m <= 1024), then per dimension, in raw-observation order:
//            str name
//            u32 encoder: 1 = bins, 2 = sigmoid, 3 = growth
//            bins:    u32 not_seen (0 or 1), u32 n edges (>= 2), n x f64 edges (finite, strictly
//                     ascending)
//            sigmoid: f64 tau, f64 a, f64 b      (tau, a normal positive, all finite)
//            growth:  f64 tau, f64 a             (tau, a normal positive, all finite)
//          tabular (every encoder is bins):
//            u64 S states (the product of the dimensions' bin counts, <= 2^24)
//            S x A f64 Q values, state-major: Q(s, a) at index s A + a (all finite)
//            S x i64 visit counts c(s) (>= 0)
//          fourier (every encoder is sigmoid or growth):
//            u32 set: 1 = decoupled, 2 = full;  u32 order k (>= 1);  f64 tau (2^-1022 <= tau <=
//            1e300)
//            u64 F features: m k + 1 (decoupled) or (k + 1)^m <= 2^16 (full)
//            A x F f64 weights, action-major: w(a, f) at index a F + f (all finite, and for each
//            action sum_f |w(a, f)| <= 1e300, so that no Q value can overflow)
//  end-8 8 u64 checksum: FNV-1a 64 of every byte before it (offset basis 0xcbf29ce484222325,
//          prime 0x100000001b3: h = basis; for each byte h = (h XOR byte) * prime mod 2^64)
// Nothing follows the checksum.
//
// State mapping (the farm's formulas; raw values are given in dimension order):
//   bins    the n edges of the layout, e_0 < ... < e_{n-1}, make n - 1 bins: bin i for
//           e_i <= x < e_{i+1}, values beyond the edges clamp to bin 0 or n - 2; NaN ("not seen")
//           is bin n - 1 when not_seen (n bins in all), otherwise an error. The table state is the
//           mixed-radix index of the bins, first dimension most significant.
//   sigmoid f(x) = tau / (1 + exp(-a (x - b)));   growth f(x) = tau (1 - exp(-a max(x, 0)));
//           NaN is an error.
//   fourier x_i = clamp(f_i(raw_i), 0, tau) with the basis tau; features cos(pi/tau <c, x>), the
//           coefficient vectors c ordered as learn::FourierBasis orders them: decoupled row 0 is
//           the constant, row 1 + i k + (j - 1) is j e_i; full rows are the mixed radix of c
//           (first dimension most significant). Decoupled features use the farm's cosine
//           recurrence cos(j t) = 2 cos t cos((j-1) t) - cos((j-2) t), so they equal the farm's
//           bit for bit (compile without floating-point contraction, e.g. -ffp-contract=off on
//           targets with FMA). Q(s, a) = sum_f w(a, f) phi_f, summed in feature order.
//   greedy  the highest Q among the allowed actions, ties broken by the lowest index; a NaN Q
//           (only a caller's own values can hold one) loses to any number wherever it stands.

#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__ > 0)
#error \
    "headstart/policy.hpp: NaN marks a dimension as not seen; build without -ffast-math / -ffinite-math-only"
#endif

#ifndef HEADSTART_POLICY_EXCEPTIONS
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(_CPPUNWIND)
#define HEADSTART_POLICY_EXCEPTIONS 1
#else
#define HEADSTART_POLICY_EXCEPTIONS 0
#endif
#endif

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace headstart {
namespace policy {

static_assert(std::numeric_limits<double>::is_iec559, "policy files store IEEE-754 doubles");

/// The format version the farm writes, and the oldest this reader still understands.
constexpr std::uint32_t kFormatVersion = 2;
constexpr std::uint32_t kOldestFormatVersion = 1;
/// The first 8 bytes of every policy file.
constexpr char kMagic[8] = {'H', 'S', 'P', 'O', 'L', 'I', 'C', 'Y'};
/// Largest table and full Fourier basis the farm builds (TabularEncoding, FourierBasis limits).
constexpr std::uint64_t kMaxStates = std::uint64_t{1} << 24;
constexpr std::uint64_t kMaxFullFeatures = std::uint64_t{1} << 16;
/// Bounds that keep a loaded policy's memory within the file's size plus a fixed amount.
constexpr std::uint64_t kMaxFileBytes = std::uint64_t{1} << 28;
constexpr std::uint32_t kMaxActions = 1024;
constexpr std::uint32_t kMaxDimensions = 1024;
constexpr std::size_t kMaxNameBytes = 256;
constexpr std::size_t kMaxProvenanceBytes = 65536;
/// Range of the basis tau: pi / tau and k m tau stay finite.
constexpr double kMinTau = std::numeric_limits<double>::min();
constexpr double kMaxTau = 1e300;
/// Bound on sum_f |w(a, f)|: |Q| <= this, whatever the features.
constexpr double kMaxWeightSum = 1e300;

/// Any problem with a policy file or with an observation given to it (the exception form).
class PolicyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Kind : std::uint32_t { kTabular = 1, kFourier = 2 };
enum class EncoderKind : std::uint32_t { kBins = 1, kSigmoid = 2, kGrowth = 3 };
enum class FourierSet : std::uint32_t { kDecoupled = 1, kFull = 2 };

/// FNV-1a 64 over bytes, continuing from `hash` (the file's checksum; see the format above).
inline std::uint64_t Fnv1a64(const unsigned char* data, std::size_t size,
                             std::uint64_t hash = 0xcbf29ce484222325ULL) {
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= data[i];
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

/// Why `name` cannot be an action or dimension name, or nullptr when it can (see the format).
inline const char* NameProblem(const std::string& name) {
  if (name.empty()) return "is empty";
  if (name.size() > kMaxNameBytes) return "is longer than 256 bytes";
  for (const char c : name) {
    if (c == ' ') return "contains a space";
    if (c == '|' || c == ',') return "contains '|' or ',' (observation-line separators)";
    if (c < '!' || c > '~') return "contains a byte that is not printable ASCII";
  }
  return nullptr;
}

/// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past
/// U+10FFFF).
inline bool IsUtf8(const std::string& text) {
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    const std::size_t n = c < 0x80         ? 1
                          : (c >> 5) == 6  ? 2
                          : (c >> 4) == 14 ? 3
                          : (c >> 3) == 30 ? 4
                                           : 0;
    if (n == 0 || i + n > text.size()) return false;
    std::uint32_t code = n == 1 ? c : c & (0x7f >> n);
    for (std::size_t k = 1; k < n; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      if ((next >> 6) != 2) return false;
      code = (code << 6) | (next & 0x3f);
    }
    static constexpr std::uint32_t kLeast[] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < kLeast[n] || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return false;
    i += n;
  }
  return true;
}

/// Why `text` cannot be a robot, task or job id (see the format), or nullptr when it can.
inline const char* LabelProblem(const std::string& text) {
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) return "contains a control character";
  }
  if (!IsUtf8(text)) return "is not UTF-8 text";
  return nullptr;
}

/// Why `text` cannot be a provenance string, or nullptr when it can (see the format).
inline const char* ProvenanceProblem(const std::string& text) {
  if (text.size() > kMaxProvenanceBytes) return "is longer than 65536 bytes";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\n') || byte == 0x7f) return "contains a control character";
  }
  if (!IsUtf8(text)) return "is not UTF-8 text";
  if (!text.empty() && text.back() != '\n') return "does not end its last line with '\\n'";
  return nullptr;
}

/// One state dimension: its name and how a raw value is encoded.
struct Dimension {
  std::string name;
  EncoderKind kind = EncoderKind::kBins;
  std::vector<double> edges;  // kBins
  bool has_not_seen_bin = false;
  double tau = 0.0, a = 0.0, b = 0.0;  // kSigmoid, kGrowth (b unused by kGrowth)

  /// Regular bins plus the not-seen bin if any (kBins only).
  int Bins() const { return static_cast<int>(edges.size()) - 1 + (has_not_seen_bin ? 1 : 0); }
  /// The bin of a raw value; -1 for NaN without a not-seen bin.
  int Bin(double x) const {
    const int regular = static_cast<int>(edges.size()) - 1;
    if (std::isnan(x)) return has_not_seen_bin ? regular : -1;
    // The number of interior edges e_1..e_{n-1} that are <= x.
    const auto first = edges.begin() + 1, last = edges.end() - 1;
    return static_cast<int>(std::upper_bound(first, last, x) - first);
  }
  /// The squashed value in [0, tau]; NaN for NaN.
  double Squash(double x) const {
    if (kind == EncoderKind::kSigmoid) return tau / (1.0 + std::exp(-a * (x - b)));
    return tau * (1.0 - std::exp(-a * std::max(x, 0.0)));
  }
};

namespace detail {

inline bool SetError(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

// Bounds-checked little-endian cursor over [begin, end) of a file's bytes. The first failure is
// kept (with its byte offset); later reads return 0 and later failures are ignored, so a caller
// checks ok() before it uses what it read.
class Cursor {
 public:
  Cursor(const unsigned char* data, std::size_t begin, std::size_t end, const std::string& source,
         std::string* error)
      : data_(data), at_(begin), end_(end), source_(source), error_(error) {}

  bool ok() const { return ok_; }
  std::size_t remaining() const { return end_ - at_; }

  bool Fail(const std::string& what) {
    if (ok_) {
      ok_ = false;
      SetError(error_, source_ + ": " + what + " (at byte " + std::to_string(at_) + ")");
    }
    return false;
  }
  bool Need(std::uint64_t bytes, const char* what) {
    if (!ok_) return false;
    if (bytes > remaining()) {
      return Fail(std::string("truncated or corrupt: ") + what + " needs " + std::to_string(bytes) +
                  " bytes, only " + std::to_string(remaining()) + " remain");
    }
    return true;
  }
  std::uint64_t Unsigned(int bytes, const char* what) {
    if (!Need(static_cast<std::uint64_t>(bytes), what)) return 0;
    std::uint64_t value = 0;
    for (int i = 0; i < bytes; ++i) {
      value |= static_cast<std::uint64_t>(data_[at_ + static_cast<std::size_t>(i)]) << (8 * i);
    }
    at_ += static_cast<std::size_t>(bytes);
    return value;
  }
  std::uint32_t U32(const char* what) { return static_cast<std::uint32_t>(Unsigned(4, what)); }
  std::uint64_t U64(const char* what) { return Unsigned(8, what); }
  double RawF64(const char* what) {
    const std::uint64_t bits = Unsigned(8, what);
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  double F64(const std::string& what) {
    const double value = RawF64("a number");
    if (ok_ && !std::isfinite(value)) Fail(what + " is not a finite number");
    return value;
  }
  std::int64_t RawI64(const char* what) {
    const std::uint64_t bits = Unsigned(8, what);
    std::int64_t value = 0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  std::string Str(const char* what) {
    const std::uint64_t length = U32(what);
    if (!Need(length, what)) return std::string();
    std::string text(reinterpret_cast<const char*>(data_ + at_), static_cast<std::size_t>(length));
    at_ += static_cast<std::size_t>(length);
    return text;
  }
  // A count of items that each take at least `bytes_each` bytes: bounded by `limit` and by what
  // remains, so an absurd count fails here instead of in an allocation.
  std::size_t Count(std::uint64_t count, std::uint64_t bytes_each, std::uint64_t limit,
                    const char* what) {
    if (!ok_) return 0;
    if (count > limit) {
      Fail("truncated or corrupt: " + std::to_string(count) + " " + what + " (at most " +
           std::to_string(limit) + ")");
      return 0;
    }
    if (bytes_each > 0 && count > remaining() / bytes_each) {
      Fail("truncated or corrupt: " + std::to_string(count) + " " + what + " need at least " +
           std::to_string(bytes_each) + " bytes each, only " + std::to_string(remaining()) +
           " remain");
      return 0;
    }
    return static_cast<std::size_t>(count);
  }

 private:
  const unsigned char* data_;
  std::size_t at_;
  std::size_t end_;
  const std::string& source_;
  std::string* error_;
  bool ok_ = true;
};

inline std::string Hex(std::uint64_t value) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string text = "0x";
  for (int shift = 60; shift >= 0; shift -= 4) text += kDigits[(value >> shift) & 0xf];
  return text;
}

}  // namespace detail

/// A loaded policy: the state encoding and the learned values of one exported job. A
/// default-constructed Policy is empty (no actions); every query on it fails cleanly.
class Policy {
 public:
  Policy() = default;

  // ---- error-code API (every build) ----------------------------------------------------------

  /// Reads and validates a policy file. On failure returns false, sets *error (when given) to a
  /// message naming `path`, and leaves the policy empty. Only regular files of at most
  /// kMaxFileBytes are read; their size is checked before any byte is.
  bool TryLoad(const std::string& path, std::string* error = nullptr) {
    Clear();
    std::error_code ec;
    const std::filesystem::file_status status = std::filesystem::status(path, ec);
    if (status.type() == std::filesystem::file_type::not_found) {
      return detail::SetError(error, path + ": cannot open policy file (no such file)");
    }
    if (ec)
      return detail::SetError(error, path + ": cannot open policy file (" + ec.message() + ")");
    if (std::filesystem::is_directory(status)) {
      return detail::SetError(error, path + ": is a directory, not a policy file");
    }
    if (!std::filesystem::is_regular_file(status)) {
      return detail::SetError(
          error, path + ": not a regular file (a device, pipe or socket), " + "not a policy file");
    }
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec)
      return detail::SetError(error, path + ": cannot read policy file (" + ec.message() + ")");
    if (size == 0) return detail::SetError(error, path + ": policy file is empty");
    if (size > kMaxFileBytes) {
      return detail::SetError(error, path + ": " + std::to_string(size) +
                                         " bytes is more than a policy file may hold (" +
                                         std::to_string(kMaxFileBytes) + "): not a policy file");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) return detail::SetError(error, path + ": cannot open policy file (not readable)");
    std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (static_cast<std::uintmax_t>(in.gcount()) != size ||
        in.peek() != std::ifstream::traits_type::eof()) {
      return detail::SetError(error, path + ": cannot read policy file (it changed while read)");
    }
    return TryFromBytes(bytes.data(), bytes.size(), error, path);
  }

  /// Parses and validates the bytes of a policy file (e.g. memory-mapped or in flash); `source`
  /// names it in error messages. Same failure contract as TryLoad.
  bool TryFromBytes(const void* data, std::size_t size, std::string* error = nullptr,
                    const std::string& source = "policy") {
    Clear();
    if (data == nullptr && size > 0) return detail::SetError(error, source + ": no data");
    if (!Parse(static_cast<const unsigned char*>(data), size, source, error)) {
      Clear();
      return false;
    }
    return true;
  }

  /// The table state of `count` raw values (tabular policies).
  bool TryState(const double* raw, std::size_t count, int* state,
                std::string* error = nullptr) const {
    if (!RequireKind(Kind::kTabular, "a table state", error)) return false;
    if (!CheckInputs(count, error)) return false;
    std::uint64_t index = 0;
    for (std::size_t i = 0; i < dims_.size(); ++i) {
      const int bin = dims_[i].Bin(raw[i]);
      if (bin < 0) {
        return detail::SetError(error, "policy: dimension '" + dims_[i].name +
                                           "' is NaN (not seen) but has no not-seen bin");
      }
      index = index * static_cast<std::uint64_t>(dims_[i].Bins()) + static_cast<std::uint64_t>(bin);
    }
    *state = static_cast<int>(index);
    return true;
  }
  /// Q(s, .) of a table state into q[0, actions).
  bool TryStateValues(int state, double* q, std::size_t q_count,
                      std::string* error = nullptr) const {
    if (!CheckState(state, error) || !CheckOutputs(q_count, actions_.size(), "Q", error)) {
      return false;
    }
    const double* first = values_.data() + static_cast<std::size_t>(state) * actions_.size();
    std::copy(first, first + actions_.size(), q);
    return true;
  }
  /// The squashed state f_i(raw_i) (before clamping to [0, tau]) into x[0, inputs()) (Fourier).
  bool TryEncode(const double* raw, std::size_t count, double* x, std::size_t x_count,
                 std::string* error = nullptr) const {
    if (!RequireKind(Kind::kFourier, "Encode", error) || !CheckInputs(count, error) ||
        !CheckOutputs(x_count, dims_.size(), "encoded", error) || !CheckSeen(raw, error)) {
      return false;
    }
    for (std::size_t i = 0; i < dims_.size(); ++i) x[i] = dims_[i].Squash(raw[i]);
    return true;
  }
  /// Fourier features phi(raw) into phi[0, features()), as the farm's FourierBasis::Evaluate.
  bool TryFeatures(const double* raw, std::size_t count, double* phi, std::size_t phi_count,
                   std::string* error = nullptr) const {
    if (!RequireKind(Kind::kFourier, "Features", error) || !CheckInputs(count, error) ||
        !CheckOutputs(phi_count, features_, "feature", error) || !CheckSeen(raw, error)) {
      return false;
    }
    ForEachFeature(raw, [phi](std::size_t f, double value) { phi[f] = value; });
    return true;
  }
  /// Q values of every action for `count` raw values into q[0, actions).
  bool TryQValues(const double* raw, std::size_t count, double* q, std::size_t q_count,
                  std::string* error = nullptr) const {
    if (kind_ == Kind::kTabular) {
      int state = 0;
      return TryState(raw, count, &state, error) && TryStateValues(state, q, q_count, error);
    }
    if (!CheckInputs(count, error) || !CheckOutputs(q_count, actions_.size(), "Q", error) ||
        !CheckSeen(raw, error)) {
      return false;
    }
    const std::size_t actions = actions_.size();
    for (std::size_t a = 0; a < actions; ++a) q[a] = 0.0;
    const double* w = values_.data();
    const std::size_t stride = features_;
    // Feature by feature, each action's sum in feature order (the farm's order).
    ForEachFeature(raw, [&](std::size_t f, double value) {
      for (std::size_t a = 0; a < actions; ++a) q[a] += w[a * stride + f] * value;
    });
    return true;
  }
  /// The allowed action with the highest of q[0, count), ties broken by the lowest index, a NaN
  /// losing to any number. `allowed` holds one flag per action (nullptr: all allowed).
  bool TryGreedy(const double* q, std::size_t count, const bool* allowed, int* action,
                 std::string* error = nullptr) const {
    return GreedyOver(q, count, error, action,
                      [allowed](std::size_t a) { return allowed == nullptr || allowed[a]; });
  }
  /// TryQValues into q, then TryGreedy.
  bool TryGreedyAction(const double* raw, std::size_t count, const bool* allowed, double* q,
                       std::size_t q_count, int* action, std::string* error = nullptr) const {
    return TryQValues(raw, count, q, q_count, error) &&
           TryGreedy(q, actions_.size(), allowed, action, error);
  }

  // ---- accessors (every build) ----------------------------------------------------------------

  /// False for a default-constructed policy or one whose load failed.
  bool loaded() const { return !actions_.empty(); }
  Kind kind() const { return kind_; }
  std::uint32_t version() const { return version_; }
  const std::string& robot() const { return robot_; }
  const std::string& task() const { return task_; }
  const std::string& job() const { return job_; }
  /// Build and inputs of the run that learned the values (empty in version 1 files).
  const std::string& provenance() const { return provenance_; }
  const std::vector<std::string>& actions() const { return actions_; }
  /// Index of the action called `name`, or -1.
  int ActionIndex(const std::string& name) const {
    for (std::size_t i = 0; i < actions_.size(); ++i) {
      if (actions_[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
  const std::vector<Dimension>& dimensions() const { return dims_; }
  /// How many raw values an observation has (one per dimension).
  std::size_t inputs() const { return dims_.size(); }
  /// Number of table states (0 for a Fourier policy).
  std::uint64_t states() const { return kind_ == Kind::kTabular ? states_ : 0; }
  /// Every visit count c(s), in state order (empty for a Fourier policy).
  const std::vector<std::int64_t>& visits() const { return visits_; }
  FourierSet fourier_set() const { return set_; }
  int order() const { return static_cast<int>(order_); }
  /// The basis domain [0, tau] (0 for a tabular policy).
  double tau() const { return tau_; }
  std::size_t features() const { return kind_ == Kind::kFourier ? features_ : 0; }
  /// Weights [action, feature], action-major.
  const std::vector<double>& weights() const { return values_; }
  /// The stored values as in the file: Q [state, action], state-major (tabular) or weights
  /// [action, feature], action-major (Fourier).
  const std::vector<double>& values() const { return values_; }

#if HEADSTART_POLICY_EXCEPTIONS
  // ---- exception API: the error-code API, throwing PolicyError with its message --------------

  /// Reads and validates a policy file; throws PolicyError naming `path` for any problem.
  static Policy Load(const std::string& path) {
    Policy p;
    std::string error;
    if (!p.TryLoad(path, &error)) throw PolicyError(error);
    return p;
  }
  /// Parses and validates the bytes of a policy file; `source` names it in error messages.
  static Policy FromBytes(const void* data, std::size_t size,
                          const std::string& source = "policy") {
    Policy p;
    std::string error;
    if (!p.TryFromBytes(data, size, &error, source)) throw PolicyError(error);
    return p;
  }
  static Policy FromBytes(const std::vector<unsigned char>& bytes,
                          const std::string& source = "policy") {
    return FromBytes(bytes.data(), bytes.size(), source);
  }

  /// The table state of a raw observation; throws PolicyError for a Fourier policy, a wrong count
  /// of values or NaN where a dimension has no not-seen bin.
  int State(const double* raw, std::size_t count) const {
    int state = 0;
    Check([&](std::string* e) { return TryState(raw, count, &state, e); });
    return state;
  }
  int State(const std::vector<double>& raw) const { return State(raw.data(), raw.size()); }
  /// Q(s, .) of a table state; throws PolicyError for a state out of range.
  std::vector<double> StateValues(int state) const {
    std::vector<double> q(actions_.size());
    Check([&](std::string* e) { return TryStateValues(state, q.data(), q.size(), e); });
    return q;
  }
  /// The expert's visit count c(s) of a table state.
  std::int64_t Visits(int state) const {
    Check([&](std::string* e) { return CheckState(state, e); });
    return visits_[static_cast<std::size_t>(state)];
  }
  /// The squashed state f_i(raw_i) (before clamping to [0, tau]); throws PolicyError for a tabular
  /// policy, a wrong count of values or NaN.
  std::vector<double> Encode(const std::vector<double>& raw) const {
    std::vector<double> x(dims_.size());
    Check([&](std::string* e) { return TryEncode(raw.data(), raw.size(), x.data(), x.size(), e); });
    return x;
  }
  /// Fourier features phi(raw), as the farm's FourierBasis::Evaluate computes them.
  std::vector<double> Features(const std::vector<double>& raw) const {
    std::vector<double> phi(features_);
    Check([&](std::string* e) {
      return TryFeatures(raw.data(), raw.size(), phi.data(), phi.size(), e);
    });
    return phi;
  }
  /// Q values of every action into q[0, actions) (no allocation).
  void QValues(const double* raw, std::size_t count, double* q, std::size_t q_count) const {
    Check([&](std::string* e) { return TryQValues(raw, count, q, q_count, e); });
  }
  /// Q values of every action for a raw observation (throws PolicyError as State / Encode do).
  std::vector<double> QValues(const std::vector<double>& raw) const {
    std::vector<double> q(actions_.size());
    QValues(raw.data(), raw.size(), q.data(), q.size());
    return q;
  }
  /// The allowed action with the highest value (see TryGreedy); throws PolicyError for a wrong
  /// size or none allowed.
  int Greedy(const double* q, std::size_t count, const bool* allowed = nullptr) const {
    int action = -1;
    Check([&](std::string* e) { return TryGreedy(q, count, allowed, &action, e); });
    return action;
  }
  /// `allowed` holds one flag per action (empty: all allowed).
  int Greedy(const std::vector<double>& q, const std::vector<bool>& allowed = {}) const {
    if (!allowed.empty() && allowed.size() != actions_.size()) {
      throw PolicyError("policy: allowed mask has " + std::to_string(allowed.size()) +
                        " entries for " + std::to_string(actions_.size()) + " actions");
    }
    int action = -1;
    Check([&](std::string* e) {
      return GreedyOver(q.data(), q.size(), e, &action,
                        [&allowed](std::size_t a) { return allowed.empty() || allowed[a]; });
    });
    return action;
  }
  /// Greedy(QValues(raw), allowed).
  int GreedyAction(const std::vector<double>& raw, const std::vector<bool>& allowed = {}) const {
    return Greedy(QValues(raw), allowed);
  }
#endif

 private:
  static constexpr double kPi = 3.141592653589793238462643383279502884;
  // Most dimensions a full basis can have: (k + 1)^m <= 2^16 with k >= 1.
  static constexpr std::size_t kMaxFullDimensions = 16;

#if HEADSTART_POLICY_EXCEPTIONS
  // Runs an error-code call and throws its message: a local string (no allocation unless it
  // fails), so concurrent const calls on one Policy stay safe.
  template <typename Call>
  static void Check(Call call) {
    std::string error;
    if (!call(&error)) throw PolicyError(error);
  }
#endif

  void Clear() {
    kind_ = Kind::kTabular;
    version_ = 0;
    robot_.clear();
    task_.clear();
    job_.clear();
    provenance_.clear();
    actions_.clear();
    dims_.clear();
    states_ = 0;
    values_.clear();
    visits_.clear();
    set_ = FourierSet::kDecoupled;
    order_ = 0;
    tau_ = 0.0;
    features_ = 0;
  }

  double Clamp(double value) const { return std::clamp(value, 0.0, tau_); }

  bool RequireKind(Kind kind, const char* what, std::string* error) const {
    if (!loaded()) return detail::SetError(error, "policy: no policy is loaded");
    if (kind_ == kind) return true;
    return detail::SetError(error, std::string("policy: ") + what + " needs a " +
                                       (kind == Kind::kTabular ? "tabular" : "Fourier") +
                                       " policy");
  }
  bool CheckInputs(std::size_t count, std::string* error) const {
    if (!loaded()) return detail::SetError(error, "policy: no policy is loaded");
    if (count == dims_.size()) return true;
    return detail::SetError(error, "policy: observation has " + std::to_string(count) +
                                       " values, the state has " + std::to_string(dims_.size()) +
                                       " dimensions");
  }
  static bool CheckOutputs(std::size_t count, std::size_t needed, const char* what,
                           std::string* error) {
    if (count >= needed) return true;
    return detail::SetError(error, "policy: room for " + std::to_string(count) + " " + what +
                                       " values, " + std::to_string(needed) + " needed");
  }
  bool CheckSeen(const double* raw, std::string* error) const {
    for (std::size_t i = 0; i < dims_.size(); ++i) {
      if (std::isnan(raw[i])) {
        return detail::SetError(error, "policy: dimension '" + dims_[i].name + "' is NaN");
      }
    }
    return true;
  }
  bool CheckState(int state, std::string* error) const {
    if (!RequireKind(Kind::kTabular, "a table state", error)) return false;
    if (state >= 0 && static_cast<std::uint64_t>(state) < states_) return true;
    return detail::SetError(error, "policy: state " + std::to_string(state) + " out of range [0, " +
                                       std::to_string(states_) + ")");
  }

  template <typename IsAllowed>
  bool GreedyOver(const double* q, std::size_t count, std::string* error, int* action,
                  IsAllowed is_allowed) const {
    if (count != actions_.size()) {
      return detail::SetError(error, "policy: " + std::to_string(count) + " values for " +
                                         std::to_string(actions_.size()) + " actions");
    }
    int best = -1;
    for (std::size_t a = 0; a < count; ++a) {
      if (!is_allowed(a)) continue;
      if (best < 0) {
        best = static_cast<int>(a);
        continue;
      }
      const double held = q[static_cast<std::size_t>(best)];
      if (q[a] > held || (std::isnan(held) && !std::isnan(q[a]))) best = static_cast<int>(a);
    }
    if (best < 0) return detail::SetError(error, "policy: no action is allowed");
    *action = best;
    return true;
  }

  // Calls emit(f, phi_f) for every feature in order, without allocating: the farm's arithmetic
  // (decoupled cosine recurrence; full coefficients as the mixed radix of f). Inputs checked.
  template <typename Emit>
  void ForEachFeature(const double* raw, Emit emit) const {
    const double scale = kPi / tau_;
    const std::size_t m = dims_.size();
    if (set_ == FourierSet::kDecoupled) {
      emit(0, 1.0);
      for (std::size_t i = 0; i < m; ++i) {
        const double c1 = std::cos(scale * Clamp(dims_[i].Squash(raw[i])));
        const double two_c1 = 2.0 * c1;
        const std::size_t row = 1 + i * order_;
        double before = 1.0, last = c1;
        emit(row, c1);
        for (std::size_t j = 1; j < order_; ++j) {
          const double next = two_c1 * last - before;
          emit(row + j, next);
          before = last;
          last = next;
        }
      }
      return;
    }
    double x[kMaxFullDimensions];
    std::size_t digits[kMaxFullDimensions] = {};
    for (std::size_t i = 0; i < m; ++i) x[i] = Clamp(dims_[i].Squash(raw[i]));
    for (std::size_t f = 0; f < features_; ++f) {
      double dot = 0.0;
      for (std::size_t i = 0; i < m; ++i) dot += static_cast<double>(digits[i]) * x[i];
      emit(f, std::cos(scale * dot));
      for (std::size_t i = m; i-- > 0;) {  // last dimension least significant
        if (++digits[i] <= order_) break;
        digits[i] = 0;
      }
    }
  }

  // Every check returns false with the message in *error (when given); Clear() follows.
  bool Parse(const unsigned char* bytes, std::size_t size, const std::string& source,
             std::string* error) {
    constexpr std::size_t kHeader = 24, kChecksum = 8;
    if (size < sizeof kMagic || std::memcmp(bytes, kMagic, sizeof kMagic) != 0) {
      return detail::SetError(
          error, source + ": not a headstart policy file (it does not start with HSPOLICY)");
    }
    if (size < kHeader + kChecksum) {
      return detail::SetError(error, source + ": truncated policy file: " + std::to_string(size) +
                                         " bytes, even an empty policy has " +
                                         std::to_string(kHeader + kChecksum));
    }
    detail::Cursor header(bytes, sizeof kMagic, kHeader, source, error);
    version_ = header.U32("format version");
    if (version_ < kOldestFormatVersion || version_ > kFormatVersion) {
      return detail::SetError(error, source + ": policy format version " +
                                         std::to_string(version_) +
                                         " is not supported (this reader knows versions " +
                                         std::to_string(kOldestFormatVersion) + " to " +
                                         std::to_string(kFormatVersion) + ")");
    }
    const std::uint32_t kind = header.U32("kind");
    const std::uint64_t declared = header.U64("file size");
    if (declared != size) {
      return detail::SetError(
          error, source + (size < declared ? ": truncated policy file: " : ": policy file has ") +
                     std::to_string(size) + " bytes, its header says " + std::to_string(declared) +
                     (size < declared ? "" : " (trailing bytes after the checksum)"));
    }
    if (size > kMaxFileBytes) {
      return detail::SetError(error, source + ": " + std::to_string(size) +
                                         " bytes is more than a policy file may hold (" +
                                         std::to_string(kMaxFileBytes) + ")");
    }
    detail::Cursor tail(bytes, size - kChecksum, size, source, error);
    const std::uint64_t stored = tail.U64("checksum");
    const std::uint64_t computed = Fnv1a64(bytes, size - kChecksum);
    if (stored != computed) {
      return detail::SetError(error, source + ": checksum mismatch (stored " + detail::Hex(stored) +
                                         ", computed " + detail::Hex(computed) +
                                         "): the file is damaged");
    }
    if (kind != static_cast<std::uint32_t>(Kind::kTabular) &&
        kind != static_cast<std::uint32_t>(Kind::kFourier)) {
      return detail::SetError(error, source + ": unknown policy kind " + std::to_string(kind) +
                                         " (1 = tabular, 2 = fourier)");
    }
    kind_ = static_cast<Kind>(kind);

    // The checksum proves the bytes are what the writer wrote, not that the writer was ours:
    // every count is still bounded and every value checked.
    detail::Cursor in(bytes, kHeader, size - kChecksum, source, error);
    robot_ = in.Str("robot");
    task_ = in.Str("task");
    job_ = in.Str("job id");
    if (!in.ok()) return false;
    for (const auto& [label, text] : {std::pair<const char*, const std::string*>{"robot", &robot_},
                                      {"task", &task_},
                                      {"job id", &job_}}) {
      if (const char* problem = LabelProblem(*text))
        return in.Fail(std::string(label) + " " + problem);
    }
    if (version_ >= 2) {
      provenance_ = in.Str("provenance");
      if (!in.ok()) return false;
      if (const char* problem = ProvenanceProblem(provenance_)) {
        return in.Fail(std::string("provenance ") + problem);
      }
    }
    const std::size_t actions = in.Count(in.U32("action count"), 5, kMaxActions, "actions");
    if (!in.ok()) return false;
    if (actions < 1) return in.Fail("a policy needs at least one action");
    actions_.reserve(actions);
    for (std::size_t a = 0; a < actions; ++a) {
      std::string name = in.Str("an action name");
      if (!in.ok()) return false;
      const bool used = std::find(actions_.begin(), actions_.end(), name) != actions_.end();
      if (!CheckName(in, name, "action " + std::to_string(a), used)) return false;
      actions_.push_back(std::move(name));
    }
    const std::size_t dims = in.Count(in.U32("dimension count"), 13, kMaxDimensions, "dimensions");
    if (!in.ok()) return false;
    if (dims < 1) return in.Fail("a policy needs at least one state dimension");
    dims_.reserve(dims);
    for (std::size_t i = 0; i < dims; ++i) {
      Dimension d;
      if (!ReadDimension(in, i, kind_, dims_, d)) return false;
      dims_.push_back(std::move(d));
    }
    if (kind_ == Kind::kTabular) {
      if (!ReadTable(in, actions)) return false;
    } else if (!ReadFourier(in, actions, dims)) {
      return false;
    }
    if (in.remaining() != 0) {
      return in.Fail(std::to_string(in.remaining()) + " unexpected bytes before the checksum");
    }
    return true;
  }

  static bool CheckName(detail::Cursor& in, const std::string& name, const std::string& where,
                        bool used_before) {
    if (const char* problem = NameProblem(name)) {
      std::string shown;  // printable and short, whatever the file holds
      for (const char c : name.substr(0, 64)) shown += (c >= ' ' && c <= '~') ? c : '?';
      return in.Fail(where + " name '" + shown + "' " + problem);
    }
    if (used_before) return in.Fail(where + " name '" + name + "' is used twice");
    return true;
  }

  bool ReadTable(detail::Cursor& in, std::size_t actions) {
    std::uint64_t expected = 1;
    for (const Dimension& d : dims_) {
      expected *= static_cast<std::uint64_t>(d.Bins());
      if (expected > kMaxStates) {
        return in.Fail("the state encoding has more than " + std::to_string(kMaxStates) +
                       " states");
      }
    }
    states_ = in.U64("state count");
    if (!in.ok()) return false;
    if (states_ != expected) {
      return in.Fail("state count " + std::to_string(states_) + " does not match the encoding's " +
                     std::to_string(expected) + " states");
    }
    // Q values and visits: (A + 1) * 8 bytes per state.
    in.Count(states_, (actions + 1) * 8, kMaxStates, "states");
    if (!in.ok()) return false;
    values_.resize(static_cast<std::size_t>(states_) * actions);
    for (std::size_t k = 0; k < values_.size(); ++k) {
      values_[k] = in.RawF64("a Q value");
      if (!std::isfinite(values_[k])) {
        return in.Fail("Q(" + std::to_string(k / actions) + ", " + actions_[k % actions] +
                       ") is not a finite number");
      }
    }
    visits_.resize(static_cast<std::size_t>(states_));
    for (std::size_t s = 0; s < visits_.size(); ++s) {
      visits_[s] = in.RawI64("a visit count");
      if (visits_[s] < 0) {
        return in.Fail("visit count of state " + std::to_string(s) + " is negative");
      }
    }
    return in.ok();
  }

  bool ReadFourier(detail::Cursor& in, std::size_t actions, std::size_t dims) {
    const std::uint32_t set = in.U32("Fourier set");
    if (!in.ok()) return false;
    if (set != static_cast<std::uint32_t>(FourierSet::kDecoupled) &&
        set != static_cast<std::uint32_t>(FourierSet::kFull)) {
      return in.Fail("unknown Fourier set " + std::to_string(set) + " (1 = decoupled, 2 = full)");
    }
    set_ = static_cast<FourierSet>(set);
    order_ = in.U32("Fourier order");
    if (!in.ok()) return false;
    if (order_ < 1) return in.Fail("Fourier order must be >= 1");
    tau_ = in.F64("Fourier tau");
    if (!in.ok()) return false;
    if (!(tau_ >= kMinTau && tau_ <= kMaxTau)) {
      return in.Fail("Fourier tau must be a normal positive number of at most 1e300");
    }
    std::uint64_t expected = 1;
    if (set_ == FourierSet::kDecoupled) {
      expected = static_cast<std::uint64_t>(dims) * order_ + 1;  // < 2^10 * 2^32: no overflow
    } else {
      for (std::size_t i = 0; i < dims; ++i) {
        expected *= static_cast<std::uint64_t>(order_) + 1;
        if (expected > kMaxFullFeatures) {
          return in.Fail("a full Fourier basis of order " + std::to_string(order_) + " in " +
                         std::to_string(dims) + " dimensions has more than " +
                         std::to_string(kMaxFullFeatures) + " features");
        }
      }
    }
    const std::uint64_t features = in.U64("feature count");
    if (!in.ok()) return false;
    if (features != expected) {
      return in.Fail("feature count " + std::to_string(features) + " does not match the basis's " +
                     std::to_string(expected));
    }
    features_ =
        in.Count(features, 8 * actions, std::numeric_limits<std::uint64_t>::max(), "features");
    if (!in.ok()) return false;
    values_.resize(actions * features_);
    for (std::size_t a = 0; a < actions; ++a) {
      double magnitude = 0.0;
      for (std::size_t f = 0; f < features_; ++f) {
        const double w = in.RawF64("a weight");
        if (!std::isfinite(w)) {
          return in.Fail("weight(" + actions_[a] + ", " + std::to_string(f) +
                         ") is not a finite number");
        }
        values_[a * features_ + f] = w;
        magnitude += std::fabs(w);
      }
      if (!(magnitude <= kMaxWeightSum)) {
        return in.Fail("the weights of action " + actions_[a] +
                       " sum to more than 1e300 in magnitude: its Q values could overflow");
      }
    }
    return in.ok();
  }

  static bool ReadDimension(detail::Cursor& in, std::size_t index, Kind policy_kind,
                            const std::vector<Dimension>& earlier, Dimension& d) {
    const std::string where = "dimension " + std::to_string(index);
    d.name = in.Str("a dimension name");
    if (!in.ok()) return false;
    const bool used = std::any_of(earlier.begin(), earlier.end(),
                                  [&d](const Dimension& other) { return other.name == d.name; });
    if (!CheckName(in, d.name, where, used)) return false;
    const std::string what = where + " ('" + d.name + "')";
    const std::uint32_t kind = in.U32("an encoder");
    if (!in.ok()) return false;
    const bool bins = kind == static_cast<std::uint32_t>(EncoderKind::kBins);
    const bool squash = kind == static_cast<std::uint32_t>(EncoderKind::kSigmoid) ||
                        kind == static_cast<std::uint32_t>(EncoderKind::kGrowth);
    if (!bins && !squash) {
      return in.Fail(what + ": unknown encoder " + std::to_string(kind) +
                     " (1 = bins, 2 = sigmoid, 3 = growth)");
    }
    if (bins != (policy_kind == Kind::kTabular)) {
      return in.Fail(what + ": a " + (bins ? "bins" : "squashing") + " encoder does not fit a " +
                     (policy_kind == Kind::kTabular ? "tabular" : "fourier") + " policy");
    }
    if (bins) {
      d.kind = EncoderKind::kBins;
      const std::uint32_t not_seen = in.U32("a not-seen flag");
      if (!in.ok()) return false;
      if (not_seen > 1) return in.Fail(what + ": not-seen flag must be 0 or 1");
      d.has_not_seen_bin = not_seen == 1;
      const std::size_t edges = in.Count(in.U32("an edge count"), 8,
                                         std::numeric_limits<std::uint32_t>::max(), "bin edges");
      if (!in.ok()) return false;
      if (edges < 2) {
        return in.Fail(what + ": need at least 2 bin edges, got " + std::to_string(edges));
      }
      d.edges.reserve(edges);
      for (std::size_t e = 0; e < edges; ++e) {
        d.edges.push_back(in.F64(what + " edge " + std::to_string(e)));
        if (!in.ok()) return false;
        if (e > 0 && !(d.edges[e] > d.edges[e - 1])) {
          return in.Fail(what + ": bin edges must be strictly ascending (edge " +
                         std::to_string(e) + ")");
        }
      }
    } else {
      d.kind = static_cast<EncoderKind>(kind);
      d.tau = in.F64(what + " tau");
      d.a = in.F64(what + " a");
      if (d.kind == EncoderKind::kSigmoid) d.b = in.F64(what + " b");
      if (!in.ok()) return false;
      if (!(d.tau >= kMinTau)) return in.Fail(what + ": tau must be a normal positive number");
      if (!(d.a >= kMinTau)) return in.Fail(what + ": a must be a normal positive number");
    }
    return true;
  }

  Kind kind_ = Kind::kTabular;
  std::uint32_t version_ = 0;
  std::string robot_, task_, job_, provenance_;
  std::vector<std::string> actions_;
  std::vector<Dimension> dims_;
  std::uint64_t states_ = 0;
  std::vector<double> values_;  // Q [state, action] or weights [action, feature]
  std::vector<std::int64_t> visits_;
  FourierSet set_ = FourierSet::kDecoupled;
  std::size_t order_ = 0;
  double tau_ = 0.0;
  std::size_t features_ = 0;
};

}  // namespace policy
}  // namespace headstart
