#pragma once
// headstart robot-side policy reader: C++17, header-only, standard library only.
//
// Loads a .policy file written by `headstart export`, maps raw observations to the learner's state
// exactly as the farm does (src/learn/state_encoding.hpp, src/learn/fourier_basis.hpp), and returns
// Q values and the greedy action among the allowed ones. Every problem with a file (wrong magic,
// unknown version, bad checksum, truncation, absurd counts, non-finite values, invalid encodings)
// throws headstart::policy::PolicyError with a message naming the file; nothing in here has
// undefined behaviour on a hostile file, and no allocation exceeds the file's size.
//
// File format, version 1 (the same text is in src/io/policy_file.hpp, the writer). All integers are
// unsigned little-endian unless marked i64 (two's complement little-endian); f64 is an IEEE-754
// binary64 bit pattern stored little-endian; str is a u32 byte count followed by that many UTF-8
// bytes (no terminator). Offsets are in bytes.
//
//   0   8  magic "HSPOLICY" (48 53 50 4F 4C 49 43 59)
//   8   4  u32 format version (1)
//  12   4  u32 kind: 1 = tabular (Q table, dribble agents), 2 = fourier (linear Q, head agents)
//  16   8  u64 total file size in bytes, checksum included
//  24      str robot, str task, str job id (any may be empty)
//          u32 A actions (>= 1), then A non-empty str action names, in action index order
//          u32 m state dimensions (>= 1), then per dimension, in raw-observation order:
//            str name (non-empty)
//            u32 encoder: 1 = bins, 2 = sigmoid, 3 = growth
//            bins:    u32 not_seen (0 or 1), u32 n edges (>= 2), n x f64 edges (finite, strictly
//                     ascending)
//            sigmoid: f64 tau, f64 a, f64 b      (tau > 0, a > 0, all finite)
//            growth:  f64 tau, f64 a             (tau > 0, a > 0, all finite)
//          tabular (every encoder is bins):
//            u64 S states (the product of the dimensions' bin counts, <= 2^24)
//            S x A f64 Q values, state-major: Q(s, a) at index s A + a (all finite)
//            S x i64 visit counts c(s) (>= 0)
//          fourier (every encoder is sigmoid or growth):
//            u32 set: 1 = decoupled, 2 = full;  u32 order k (>= 1);  f64 tau (> 0, finite)
//            u64 F features: m k + 1 (decoupled) or (k + 1)^m <= 2^16 (full)
//            A x F f64 weights, action-major: w(a, f) at index a F + f (all finite)
//  end-8 8 u64 checksum: FNV-1a 64 of every byte before it (offset basis 0xcbf29ce484222325,
//          prime 0x100000001b3: h = basis; for each byte h = (h XOR byte) * prime mod 2^64)
// Nothing follows the checksum.
//
// State mapping (the farm's formulas; raw values are given in dimension order):
//   bins    edges e_0 < ... < e_n: bin i for e_i <= x < e_{i+1}, values beyond the edges clamp to
//           bin 0 or n - 1; NaN ("not seen") is bin n when not_seen, otherwise an error. The table
//           state is the mixed-radix index of the bins, first dimension most significant.
//   sigmoid f(x) = tau / (1 + exp(-a (x - b)));   growth f(x) = tau (1 - exp(-a max(x, 0)));
//           NaN is an error.
//   fourier x_i = clamp(f_i(raw_i), 0, tau) with the basis tau; features cos(pi/tau <c, x>), the
//           coefficient vectors c ordered as learn::FourierBasis orders them: decoupled row 0 is
//           the constant, row 1 + i k + (j - 1) is j e_i; full rows are the mixed radix of c
//           (first dimension most significant). Decoupled features use the farm's cosine
//           recurrence cos(j t) = 2 cos t cos((j-1) t) - cos((j-2) t), so they equal the farm's
//           bit for bit (compile without floating-point contraction, e.g. -ffp-contract=off on
//           targets with FMA). Q(s, a) = sum_f w(a, f) phi_f, summed in feature order.
//   greedy  the highest Q among the allowed actions, ties broken by the lowest index.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace headstart {
namespace policy {

static_assert(std::numeric_limits<double>::is_iec559, "policy files store IEEE-754 doubles");

/// The format version this reader understands.
constexpr std::uint32_t kFormatVersion = 1;
/// The first 8 bytes of every policy file.
constexpr char kMagic[8] = {'H', 'S', 'P', 'O', 'L', 'I', 'C', 'Y'};
/// Largest table and full Fourier basis the farm builds (TabularEncoding, FourierBasis limits).
constexpr std::uint64_t kMaxStates = std::uint64_t{1} << 24;
constexpr std::uint64_t kMaxFullFeatures = std::uint64_t{1} << 16;

/// Any problem with a policy file or with an observation given to it.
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

/// One state dimension: its name and how a raw value is encoded.
struct Dimension {
  std::string name;
  EncoderKind kind = EncoderKind::kBins;
  std::vector<double> edges;  // kBins
  bool has_not_seen_bin = false;
  double tau = 0.0, a = 0.0, b = 0.0;  // kSigmoid, kGrowth (b unused by kGrowth)

  /// Regular bins plus the not-seen bin if any (kBins only).
  int Bins() const { return static_cast<int>(edges.size()) - 1 + (has_not_seen_bin ? 1 : 0); }
  /// The bin of a raw value; throws PolicyError for NaN without a not-seen bin.
  int Bin(double x) const {
    const int regular = static_cast<int>(edges.size()) - 1;
    if (std::isnan(x)) {
      if (!has_not_seen_bin) {
        throw PolicyError("policy: dimension '" + name +
                          "' is NaN (not seen) but has no not-seen bin");
      }
      return regular;
    }
    // The number of interior edges e_1..e_{n-1} that are <= x.
    const auto first = edges.begin() + 1, last = edges.end() - 1;
    return static_cast<int>(std::upper_bound(first, last, x) - first);
  }
  /// The squashed value in [0, tau]; throws PolicyError for NaN.
  double Squash(double x) const {
    if (std::isnan(x)) throw PolicyError("policy: dimension '" + name + "' is NaN");
    if (kind == EncoderKind::kSigmoid) return tau / (1.0 + std::exp(-a * (x - b)));
    return tau * (1.0 - std::exp(-a * std::max(x, 0.0)));
  }
};

namespace detail {

// Bounds-checked little-endian cursor over [begin, end) of a file's bytes.
class Cursor {
 public:
  Cursor(const unsigned char* data, std::size_t begin, std::size_t end, const std::string& source)
      : data_(data), at_(begin), end_(end), source_(source) {}

  std::size_t at() const { return at_; }
  std::size_t remaining() const { return end_ - at_; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw PolicyError(source_ + ": " + what + " (at byte " + std::to_string(at_) + ")");
  }
  void Need(std::uint64_t bytes, const std::string& what) const {
    if (bytes > remaining()) {
      Fail("truncated or corrupt: " + what + " needs " + std::to_string(bytes) + " bytes, only " +
           std::to_string(remaining()) + " remain");
    }
  }
  std::uint64_t Unsigned(int bytes, const std::string& what) {
    Need(static_cast<std::uint64_t>(bytes), what);
    std::uint64_t value = 0;
    for (int i = 0; i < bytes; ++i) {
      value |= static_cast<std::uint64_t>(data_[at_ + static_cast<std::size_t>(i)]) << (8 * i);
    }
    at_ += static_cast<std::size_t>(bytes);
    return value;
  }
  std::uint32_t U32(const std::string& what) {
    return static_cast<std::uint32_t>(Unsigned(4, what));
  }
  std::uint64_t U64(const std::string& what) { return Unsigned(8, what); }
  double F64(const std::string& what) {
    const std::uint64_t bits = U64(what);
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof value);
    if (!std::isfinite(value)) Fail(what + " is not a finite number");
    return value;
  }
  // For the value arrays: no message text is built unless the read fails.
  double RawF64() {
    static const std::string kWhat = "a value";
    const std::uint64_t bits = Unsigned(8, kWhat);
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  std::int64_t RawI64() {
    static const std::string kWhat = "a visit count";
    const std::uint64_t bits = Unsigned(8, kWhat);
    std::int64_t value = 0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  std::string Str(const std::string& what) {
    const std::uint64_t length = U32(what + " length");
    Need(length, what);
    std::string text(reinterpret_cast<const char*>(data_ + at_), static_cast<std::size_t>(length));
    at_ += static_cast<std::size_t>(length);
    return text;
  }
  // A count of items that each take at least `bytes_each` bytes: bounded by what remains, so an
  // absurd count fails here instead of in an allocation.
  std::size_t Count(std::uint64_t count, std::uint64_t bytes_each, const std::string& what) const {
    if (bytes_each > 0 && count > remaining() / bytes_each) {
      Fail("truncated or corrupt: " + std::to_string(count) + " " + what + " need at least " +
           std::to_string(bytes_each) + " bytes each, only " + std::to_string(remaining()) +
           " remain");
    }
    return static_cast<std::size_t>(count);
  }

 private:
  const unsigned char* data_;
  std::size_t at_;
  std::size_t end_;
  const std::string& source_;
};

inline std::string Hex(std::uint64_t value) {
  static const char kDigits[] = "0123456789abcdef";
  std::string text = "0x";
  for (int shift = 60; shift >= 0; shift -= 4) text += kDigits[(value >> shift) & 0xf];
  return text;
}

}  // namespace detail

/// A loaded policy: the state encoding and the learned values of one exported job.
class Policy {
 public:
  /// Reads and validates a policy file; throws PolicyError naming `path` for any problem.
  static Policy Load(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw PolicyError(path + ": cannot open policy file");
    // Read in chunks rather than trusting a reported size: memory follows the bytes really read.
    std::vector<unsigned char> bytes;
    std::vector<char> buffer(1 << 16);
    while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0) {
      bytes.insert(bytes.end(), buffer.begin(), buffer.begin() + in.gcount());
    }
    if (in.bad()) throw PolicyError(path + ": cannot read policy file");
    if (bytes.empty()) throw PolicyError(path + ": policy file is empty or not readable");
    return FromBytes(bytes, path);
  }

  /// Parses and validates the bytes of a policy file; `source` names it in error messages.
  static Policy FromBytes(const std::vector<unsigned char>& bytes,
                          const std::string& source = "policy") {
    Policy p;
    p.Parse(bytes, source);
    return p;
  }

  Kind kind() const { return kind_; }
  std::uint32_t version() const { return version_; }
  const std::string& robot() const { return robot_; }
  const std::string& task() const { return task_; }
  const std::string& job() const { return job_; }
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

  // Tabular policies.
  /// Number of table states (0 for a Fourier policy).
  std::uint64_t states() const { return kind_ == Kind::kTabular ? states_ : 0; }
  /// The table state of a raw observation; throws PolicyError for a Fourier policy, a wrong count
  /// of values or NaN where a dimension has no not-seen bin.
  int State(const std::vector<double>& raw) const {
    RequireKind(Kind::kTabular, "State");
    CheckInputs(raw);
    std::uint64_t index = 0;
    for (std::size_t i = 0; i < dims_.size(); ++i) {
      index = index * static_cast<std::uint64_t>(dims_[i].Bins()) +
              static_cast<std::uint64_t>(dims_[i].Bin(raw[i]));
    }
    return static_cast<int>(index);
  }
  /// Q(s, .) of a table state; throws PolicyError for a state out of range.
  std::vector<double> StateValues(int state) const {
    CheckState(state);
    const auto first = values_.begin() + static_cast<std::ptrdiff_t>(
                                             static_cast<std::size_t>(state) * actions_.size());
    return std::vector<double>(first, first + static_cast<std::ptrdiff_t>(actions_.size()));
  }
  /// The expert's visit count c(s) of a table state.
  std::int64_t Visits(int state) const {
    CheckState(state);
    return visits_[static_cast<std::size_t>(state)];
  }
  /// Every visit count c(s), in state order (empty for a Fourier policy).
  const std::vector<std::int64_t>& visits() const { return visits_; }

  // Fourier policies.
  FourierSet fourier_set() const { return set_; }
  int order() const { return static_cast<int>(order_); }
  /// The basis domain [0, tau] (0 for a tabular policy).
  double tau() const { return tau_; }
  std::size_t features() const { return kind_ == Kind::kFourier ? features_ : 0; }
  /// The squashed state f_i(raw_i) (before clamping to [0, tau]); throws PolicyError for a tabular
  /// policy, a wrong count of values or NaN.
  std::vector<double> Encode(const std::vector<double>& raw) const {
    RequireKind(Kind::kFourier, "Encode");
    CheckInputs(raw);
    std::vector<double> x(dims_.size());
    for (std::size_t i = 0; i < dims_.size(); ++i) x[i] = dims_[i].Squash(raw[i]);
    return x;
  }
  /// Fourier features phi(raw), as the farm's FourierBasis::Evaluate computes them.
  std::vector<double> Features(const std::vector<double>& raw) const {
    const std::vector<double> x = Encode(raw);
    std::vector<double> phi(features_);
    const double scale = kPi / tau_;
    const std::size_t m = dims_.size();
    if (set_ == FourierSet::kDecoupled) {
      phi[0] = 1.0;
      for (std::size_t i = 0; i < m; ++i) {
        const double c1 = std::cos(scale * Clamp(x[i]));
        const double two_c1 = 2.0 * c1;
        double* row = phi.data() + 1 + i * order_;
        double before = 1.0, last = c1;
        row[0] = c1;
        for (std::size_t j = 1; j < order_; ++j) {
          const double next = two_c1 * last - before;
          row[j] = next;
          before = last;
          last = next;
        }
      }
    } else {
      for (std::size_t f = 0; f < features_; ++f) {
        double dot = 0.0;
        for (std::size_t i = 0; i < m; ++i) dot += coefficients_[f * m + i] * Clamp(x[i]);
        phi[f] = std::cos(scale * dot);
      }
    }
    return phi;
  }
  /// Weights [action, feature], action-major.
  const std::vector<double>& weights() const { return values_; }

  // Both kinds.
  /// The stored values as in the file: Q [state, action], state-major (tabular) or weights
  /// [action, feature], action-major (Fourier).
  const std::vector<double>& values() const { return values_; }
  /// Q values of every action for a raw observation (throws PolicyError as State / Encode do).
  std::vector<double> QValues(const std::vector<double>& raw) const {
    if (kind_ == Kind::kTabular) return StateValues(State(raw));
    const std::vector<double> phi = Features(raw);
    std::vector<double> q(actions_.size());
    for (std::size_t a = 0; a < actions_.size(); ++a) {
      const double* w = values_.data() + a * features_;
      double sum = 0.0;
      for (std::size_t f = 0; f < features_; ++f) sum += w[f] * phi[f];
      q[a] = sum;
    }
    return q;
  }
  /// The allowed action with the highest value, ties broken by the lowest index. `allowed` holds
  /// one flag per action (empty: all allowed); throws PolicyError for a wrong size or none allowed.
  int Greedy(const std::vector<double>& q, const std::vector<bool>& allowed = {}) const {
    if (q.size() != actions_.size()) {
      throw PolicyError("policy: " + std::to_string(q.size()) + " values for " +
                        std::to_string(actions_.size()) + " actions");
    }
    if (!allowed.empty() && allowed.size() != actions_.size()) {
      throw PolicyError("policy: allowed mask has " + std::to_string(allowed.size()) +
                        " entries for " + std::to_string(actions_.size()) + " actions");
    }
    int best = -1;
    for (std::size_t a = 0; a < q.size(); ++a) {
      if (!allowed.empty() && !allowed[a]) continue;
      if (best < 0 || q[a] > q[static_cast<std::size_t>(best)]) best = static_cast<int>(a);
    }
    if (best < 0) throw PolicyError("policy: no action is allowed");
    return best;
  }
  /// Greedy(QValues(raw), allowed).
  int GreedyAction(const std::vector<double>& raw, const std::vector<bool>& allowed = {}) const {
    return Greedy(QValues(raw), allowed);
  }

 private:
  static constexpr double kPi = 3.141592653589793238462643383279502884;

  Policy() = default;

  double Clamp(double value) const { return std::clamp(value, 0.0, tau_); }

  void RequireKind(Kind kind, const char* what) const {
    if (kind_ != kind) {
      throw PolicyError(std::string("policy: ") + what + " needs a " +
                        (kind == Kind::kTabular ? "tabular" : "Fourier") + " policy");
    }
  }
  void CheckInputs(const std::vector<double>& raw) const {
    if (raw.size() != dims_.size()) {
      throw PolicyError("policy: observation has " + std::to_string(raw.size()) +
                        " values, the state has " + std::to_string(dims_.size()) + " dimensions");
    }
  }
  void CheckState(int state) const {
    RequireKind(Kind::kTabular, "a table state");
    if (state < 0 || static_cast<std::uint64_t>(state) >= states_) {
      throw PolicyError("policy: state " + std::to_string(state) + " out of range [0, " +
                        std::to_string(states_) + ")");
    }
  }

  void Parse(const std::vector<unsigned char>& bytes, const std::string& source) {
    constexpr std::size_t kHeader = 24, kChecksum = 8;
    const std::size_t size = bytes.size();
    if (size < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
      throw PolicyError(source + ": not a headstart policy file (it does not start with HSPOLICY)");
    }
    if (size < kHeader + kChecksum) {
      throw PolicyError(source + ": truncated policy file: " + std::to_string(size) +
                        " bytes, even an empty policy has " + std::to_string(kHeader + kChecksum));
    }
    detail::Cursor header(bytes.data(), sizeof kMagic, kHeader, source);
    version_ = header.U32("format version");
    if (version_ != kFormatVersion) {
      throw PolicyError(source + ": policy format version " + std::to_string(version_) +
                        " is not supported (this reader knows version " +
                        std::to_string(kFormatVersion) + ")");
    }
    const std::uint32_t kind = header.U32("kind");
    const std::uint64_t declared = header.U64("file size");
    if (declared != size) {
      throw PolicyError(
          source + (size < declared ? ": truncated policy file: " : ": policy file has ") +
          std::to_string(size) + " bytes, its header says " + std::to_string(declared) +
          (size < declared ? "" : " (trailing bytes after the checksum)"));
    }
    detail::Cursor tail(bytes.data(), size - kChecksum, size, source);
    const std::uint64_t stored = tail.U64("checksum");
    const std::uint64_t computed = Fnv1a64(bytes.data(), size - kChecksum);
    if (stored != computed) {
      throw PolicyError(source + ": checksum mismatch (stored " + detail::Hex(stored) +
                        ", computed " + detail::Hex(computed) + "): the file is damaged");
    }
    if (kind != static_cast<std::uint32_t>(Kind::kTabular) &&
        kind != static_cast<std::uint32_t>(Kind::kFourier)) {
      throw PolicyError(source + ": unknown policy kind " + std::to_string(kind) +
                        " (1 = tabular, 2 = fourier)");
    }
    kind_ = static_cast<Kind>(kind);

    // The checksum proves the bytes are what the writer wrote, not that the writer was ours:
    // every count is still bounded and every value checked.
    detail::Cursor in(bytes.data(), kHeader, size - kChecksum, source);
    robot_ = in.Str("robot");
    task_ = in.Str("task");
    job_ = in.Str("job id");
    const std::size_t actions = in.Count(in.U32("action count"), 5, "action names");
    if (actions < 1) in.Fail("a policy needs at least one action");
    for (std::size_t a = 0; a < actions; ++a) {
      actions_.push_back(in.Str("action name " + std::to_string(a)));
      if (actions_.back().empty()) in.Fail("action name " + std::to_string(a) + " is empty");
    }
    const std::size_t dims = in.Count(in.U32("dimension count"), 13, "dimensions");
    if (dims < 1) in.Fail("a policy needs at least one state dimension");
    for (std::size_t i = 0; i < dims; ++i) dims_.push_back(ReadDimension(in, i, kind_));

    if (kind_ == Kind::kTabular) {
      std::uint64_t expected = 1;
      for (const Dimension& d : dims_) {
        expected *= static_cast<std::uint64_t>(d.Bins());
        if (expected > kMaxStates) {
          in.Fail("the state encoding has more than " + std::to_string(kMaxStates) + " states");
        }
      }
      states_ = in.U64("state count");
      if (states_ != expected) {
        in.Fail("state count " + std::to_string(states_) + " does not match the encoding's " +
                std::to_string(expected) + " states");
      }
      // Q values and visits: (A + 1) * 8 bytes per state.
      in.Count(states_, (actions + 1) * 8, "states");
      values_.resize(static_cast<std::size_t>(states_) * actions);
      for (std::size_t k = 0; k < values_.size(); ++k) {
        values_[k] = in.RawF64();
        if (!std::isfinite(values_[k])) {
          in.Fail("Q(" + std::to_string(k / actions) + ", " + actions_[k % actions] +
                  ") is not a finite number");
        }
      }
      visits_.resize(static_cast<std::size_t>(states_));
      for (std::size_t s = 0; s < visits_.size(); ++s) {
        visits_[s] = in.RawI64();
        if (visits_[s] < 0) in.Fail("visit count of state " + std::to_string(s) + " is negative");
      }
    } else {
      const std::uint32_t set = in.U32("Fourier set");
      if (set != static_cast<std::uint32_t>(FourierSet::kDecoupled) &&
          set != static_cast<std::uint32_t>(FourierSet::kFull)) {
        in.Fail("unknown Fourier set " + std::to_string(set) + " (1 = decoupled, 2 = full)");
      }
      set_ = static_cast<FourierSet>(set);
      order_ = in.U32("Fourier order");
      if (order_ < 1) in.Fail("Fourier order must be >= 1");
      tau_ = in.F64("Fourier tau");
      if (!(tau_ > 0.0)) in.Fail("Fourier tau must be positive");
      std::uint64_t expected = 1;
      if (set_ == FourierSet::kDecoupled) {
        expected = static_cast<std::uint64_t>(dims) * order_ + 1;  // < 2^32 * 2^32: no overflow
      } else {
        for (std::size_t i = 0; i < dims; ++i) {
          expected *= static_cast<std::uint64_t>(order_) + 1;
          if (expected > kMaxFullFeatures) {
            in.Fail("a full Fourier basis of order " + std::to_string(order_) + " in " +
                    std::to_string(dims) + " dimensions has more than " +
                    std::to_string(kMaxFullFeatures) + " features");
          }
        }
      }
      const std::uint64_t features = in.U64("feature count");
      if (features != expected) {
        in.Fail("feature count " + std::to_string(features) + " does not match the basis's " +
                std::to_string(expected));
      }
      features_ = in.Count(features, 8 * actions, "features");
      values_.resize(actions * features_);
      for (std::size_t k = 0; k < values_.size(); ++k) {
        values_[k] = in.RawF64();
        if (!std::isfinite(values_[k])) {
          in.Fail("weight(" + actions_[k / features_] + ", " + std::to_string(k % features_) +
                  ") is not a finite number");
        }
      }
      if (set_ == FourierSet::kFull) {
        coefficients_.resize(features_ * dims);
        for (std::size_t f = 0; f < features_; ++f) {
          std::size_t rest = f;
          for (std::size_t i = dims; i-- > 0;) {  // last dimension least significant
            coefficients_[f * dims + i] = static_cast<double>(rest % (order_ + 1));
            rest /= order_ + 1;
          }
        }
      }
    }
    if (in.remaining() != 0) {
      in.Fail(std::to_string(in.remaining()) + " unexpected bytes before the checksum");
    }
  }

  static Dimension ReadDimension(detail::Cursor& in, std::size_t index, Kind policy_kind) {
    const std::string where = "dimension " + std::to_string(index);
    Dimension d;
    d.name = in.Str(where + " name");
    if (d.name.empty()) in.Fail(where + " has an empty name");
    const std::string what = where + " ('" + d.name + "')";
    const std::uint32_t kind = in.U32(what + " encoder");
    const bool bins = kind == static_cast<std::uint32_t>(EncoderKind::kBins);
    const bool squash = kind == static_cast<std::uint32_t>(EncoderKind::kSigmoid) ||
                        kind == static_cast<std::uint32_t>(EncoderKind::kGrowth);
    if (!bins && !squash) {
      in.Fail(what + ": unknown encoder " + std::to_string(kind) +
              " (1 = bins, 2 = sigmoid, 3 = growth)");
    }
    if (bins != (policy_kind == Kind::kTabular)) {
      in.Fail(what + ": a " + (bins ? "bins" : "squashing") + " encoder does not fit a " +
              (policy_kind == Kind::kTabular ? "tabular" : "fourier") + " policy");
    }
    if (bins) {
      d.kind = EncoderKind::kBins;
      const std::uint32_t not_seen = in.U32(what + " not-seen flag");
      if (not_seen > 1) in.Fail(what + ": not-seen flag must be 0 or 1");
      d.has_not_seen_bin = not_seen == 1;
      const std::size_t edges = in.Count(in.U32(what + " edge count"), 8, what + " edges");
      if (edges < 2) in.Fail(what + ": need at least 2 bin edges, got " + std::to_string(edges));
      for (std::size_t e = 0; e < edges; ++e) {
        d.edges.push_back(in.F64(what + " edge " + std::to_string(e)));
        if (e > 0 && !(d.edges[e] > d.edges[e - 1])) {
          in.Fail(what + ": bin edges must be strictly ascending (edge " + std::to_string(e) + ")");
        }
      }
    } else {
      d.kind = static_cast<EncoderKind>(kind);
      d.tau = in.F64(what + " tau");
      d.a = in.F64(what + " a");
      if (d.kind == EncoderKind::kSigmoid) d.b = in.F64(what + " b");
      if (!(d.tau > 0.0)) in.Fail(what + ": tau must be positive");
      if (!(d.a > 0.0)) in.Fail(what + ": a must be positive");
    }
    return d;
  }

  Kind kind_ = Kind::kTabular;
  std::uint32_t version_ = 0;
  std::string robot_, task_, job_;
  std::vector<std::string> actions_;
  std::vector<Dimension> dims_;
  std::uint64_t states_ = 0;
  std::vector<double> values_;  // Q [state, action] or weights [action, feature]
  std::vector<std::int64_t> visits_;
  FourierSet set_ = FourierSet::kDecoupled;
  std::size_t order_ = 0;
  double tau_ = 0.0;
  std::size_t features_ = 0;
  std::vector<double> coefficients_;  // full set only: [feature, dim]
};

}  // namespace policy
}  // namespace headstart
