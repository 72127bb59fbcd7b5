#include "core/random.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "core/geometry.hpp"

namespace headstart {

std::uint64_t MixBits(std::uint64_t value) {
  value += 0x9e3779b97f4a7c15ULL;
  value = (value ^ (value >> 30)) * 0xbf58476d1ce4e5b9ULL;
  value = (value ^ (value >> 27)) * 0x94d049bb133111ebULL;
  return value ^ (value >> 31);
}

std::uint64_t HashString(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

std::uint64_t DeriveSeed(std::uint64_t base, std::string_view purpose, std::uint64_t index_a,
                         std::uint64_t index_b) {
  std::uint64_t seed = MixBits(base);
  seed = MixBits(seed ^ HashString(purpose));
  seed = MixBits(seed ^ MixBits(index_a + 0x632be59bd9b4e019ULL));
  seed = MixBits(seed ^ MixBits(index_b + 0x8cb92ba72f3d8dd7ULL));
  return seed;
}

double RandomStream::Uniform() {
  // 53 random bits into [0, 1): exact and identical on every platform.
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;
}

double RandomStream::Uniform(double low, double high) { return low + (high - low) * Uniform(); }

double RandomStream::Normal(double mean, double sigma) {
  double u1 = Uniform();
  while (u1 <= 0.0) u1 = Uniform();
  const double u2 = Uniform();
  return mean + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

std::uint64_t RandomStream::Index(std::uint64_t count) {
  HEADSTART_DEMAND(count > 0, "Index needs a positive count");
  // Rejection sampling avoids modulo bias.
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % count;
  std::uint64_t draw = engine_();
  while (draw >= limit) draw = engine_();
  return draw % count;
}

bool RandomStream::Bernoulli(double p) { return Uniform() < p; }

std::string RandomStream::State() const {
  std::ostringstream out;
  out << engine_;
  return out.str();
}

void RandomStream::SetState(const std::string& state) {
  std::istringstream in(state);
  std::mt19937_64 engine;
  in >> engine;
  if (in.fail()) throw InputError("random stream state: not a valid mt19937_64 state");
  engine_ = engine;
}

}  // namespace headstart
