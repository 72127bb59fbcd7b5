#pragma once
// Policy files: what a robot loads. `headstart export` turns one results.h5 job's learned values
// (tabular Q with visit counts, or Fourier linear Q) into a self-describing binary file that the
// header-only reader include/headstart/policy.hpp loads without HDF5, Boost or Bullet. This side
// writes the files; it reads them back (`headstart inspect`, the tests, the check after a write)
// through that same header, the one decoder of the format.
//
// File format, version 2 (the same text is at the top of include/headstart/policy.hpp). All
// integers are unsigned little-endian unless marked i64 (two's complement little-endian); f64 is an
// IEEE-754 binary64 bit pattern stored little-endian; str is a u32 byte count followed by that many
// UTF-8 bytes (no terminator). Offsets are in bytes.
//
//   0   8  magic "HSPOLICY" (48 53 50 4F 4C 49 43 59)
//   8   4  u32 format version (2; version 1 files, which lack the provenance string, are read too)
//  12   4  u32 kind: 1 = tabular (Q table, dribble agents), 2 = fourier (linear Q, head agents)
//  16   8  u64 total file size in bytes, checksum included
//  24      str robot, str task, str job id (any may be empty; UTF-8 without control characters)
//          str provenance (version 2 only; may be empty): the build and inputs of the run that
//            learned the values, as "name = value" lines (git_commit, git_dirty, build_type,
//            compiler, library versions, host, ...) and "file ROLE SHA256 PATH" lines, each ending
//            in '\n'; UTF-8, at most 65536 bytes, none of them a control character other than
//            '\n'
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
// Binary rather than text: doubles travel as their exact bit patterns, tables of millions of
// values stay compact, and the reader needs no number parser whose rounding could differ on a
// robot's C library. The Fourier coefficient matrix is not stored: it is fully determined by the
// set, the order and m (learn::FourierBasis), and the exporter checks that the job's stored
// coefficients equal it.

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.hpp"
#include "learn/encoding_text.hpp"
#include "learn/fourier_basis.hpp"

namespace headstart::io {

inline constexpr std::uint32_t kPolicyFormatVersion = 2;

/// The content of a policy file.
struct PolicyData {
  enum class Kind { kTabular, kFourier };

  Kind kind = Kind::kTabular;
  /// The file's format version when decoded (a version 1 file has no provenance); written files
  /// are always kPolicyFormatVersion.
  std::uint32_t format_version = kPolicyFormatVersion;
  std::string robot;
  std::string task;
  std::string job;
  /// io::ProvenanceText of the results file the values came from ("" when it had none).
  std::string provenance;
  std::vector<std::string> actions;
  /// Dimension names with either bins (tabular) or squashes (Fourier), in raw-observation order.
  learn::ParsedEncoding encoding;
  /// Tabular: Q [state, action] and c(s).
  MatX q;
  std::vector<std::int64_t> visits;
  /// Fourier: Q(s, a) = <weights.row(a), basis features of clamp(encode(raw), 0, tau)>.
  learn::FourierSet basis = learn::FourierSet::kDecoupled;
  int order = 0;
  double tau = 0.0;
  MatX weights;  // [action, feature]
};

/// FNV-1a 64 of `size` bytes (the policy file checksum; headstart::policy::Fnv1a64).
std::uint64_t Fnv1a64(const std::uint8_t* data, std::size_t size);

/// The bytes of a policy file. Throws InputError when the data is not a valid policy (shapes,
/// non-finite values, negative counts, invalid encodings, encoder kinds that do not fit the kind).
std::vector<std::uint8_t> EncodePolicy(const PolicyData& policy);
/// Parses and validates policy bytes with headstart::policy::Policy::FromBytes; throws InputError
/// (the reader's PolicyError message) naming `source` and what is wrong (magic, version, size,
/// checksum, truncation, any invalid field).
PolicyData DecodePolicy(const std::vector<std::uint8_t>& bytes, const std::string& source);

/// True when the file is a regular file that starts with the policy magic (false for a missing,
/// short or non-regular one, such as a pipe, which is not opened).
bool IsPolicyFile(const std::string& path);
/// Reads and decodes a policy file (InputError for a missing, unreadable or invalid file).
PolicyData ReadPolicyFile(const std::string& path);
/// Writes atomically (temporary file in the same directory, fsync, rename, directory fsync) and
/// verifies the written bytes decode. Throws InputError for invalid data or an unwritable target.
void WritePolicyFile(const std::string& path, const PolicyData& policy);

/// The policy of job `job` of a results.h5: its /jobs/ID/q (tabular) or /jobs/ID/fourier group.
/// Throws InputError for an unknown job (listing some that exist), a job without either group
/// (naming what it holds) or values that do not match their encoding.
PolicyData PolicyFromResults(const std::string& results_path, const std::string& job);

/// `headstart export`: PolicyFromResults then WritePolicyFile.
void ExportPolicy(const std::string& results_path, const std::string& job,
                  const std::string& out_path);

/// For `headstart inspect` of a results.h5: the jobs that hold values `export` can write, with
/// their kind and shape. Throws InputError for a file that is not a results file.
std::string ExportableJobsText(const std::string& results_path);
/// For a job whose exported values are not what its agent acted by in the farm (dribble and duel
/// imitative learners: their own Q without the expert's; fsm: the FSM's Qhat), what it acted by;
/// "" for the others.
std::string ActedByNote(const std::string& task, const std::string& agent);
/// ActedByNote of a results file's job (its agent attribute); "" when it has none.
std::string ActedByNoteOfJob(const std::string& results_path, const std::string& job);

/// `headstart inspect` of a policy file: kind, robot, task, actions, encoding, value statistics.
std::string InspectPolicyText(const std::string& path);

}  // namespace headstart::io
