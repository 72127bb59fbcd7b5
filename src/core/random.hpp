#pragma once
// Seeded random streams. Every draw in headstart comes from a RandomStream derived from
// (run seed, job or seed index, purpose), never from time or global state, so runs repeat exactly
// whatever the thread count. Draws use the engine only (no cached distribution state) so a stream's
// whole state is its engine and can be checkpointed as text.

#include <cstdint>
#include <random>
#include <string>
#include <string_view>

namespace headstart {

/// Mixes 64 bits (SplitMix64 finaliser).
std::uint64_t MixBits(std::uint64_t value);

/// 64-bit FNV-1a of a string, for turning purposes and job ids into seed material.
std::uint64_t HashString(std::string_view text);

/// Derives a seed from a base seed, a purpose and up to two indices. Distinct purposes or indices
/// give unrelated streams.
std::uint64_t DeriveSeed(std::uint64_t base, std::string_view purpose, std::uint64_t index_a = 0,
                         std::uint64_t index_b = 0);

class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed = 0) : engine_(seed) {}

  /// Uniform in [0, 1).
  double Uniform();
  /// Uniform in [low, high).
  double Uniform(double low, double high);
  /// Standard normal times sigma plus mean (Box-Muller, no cached second value).
  double Normal(double mean = 0.0, double sigma = 1.0);
  /// Uniform integer in [0, count); count must be > 0.
  std::uint64_t Index(std::uint64_t count);
  /// True with probability p.
  bool Bernoulli(double p);

  /// The engine state as text, and back (for checkpoints). SetState throws InputError on bad text.
  std::string State() const;
  void SetState(const std::string& state);

  std::mt19937_64& engine() { return engine_; }

  bool operator==(const RandomStream& other) const { return engine_ == other.engine_; }

 private:
  std::mt19937_64 engine_;
};

}  // namespace headstart
