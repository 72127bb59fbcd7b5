// libFuzzer harness: the robot-side policy reader (include/headstart/policy.hpp) on any bytes.
// Whatever the input, the error-code API must return false or a policy whose every query works on
// raw values taken from the input; the sanitizers catch anything undefined.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "headstart/policy.hpp"

namespace {

void Exercise(const std::uint8_t* data, std::size_t size) {
  headstart::policy::Policy policy;
  std::string error;
  if (!policy.TryFromBytes(data, size, &error, "fuzz")) {
    if (error.empty()) __builtin_trap();  // every refusal says why
    return;
  }
  // Observations: the last bytes of the input as doubles, plus NaN and infinities.
  std::vector<double> raw(policy.inputs());
  std::vector<double> q(policy.actions().size());
  bool allowed[headstart::policy::kMaxActions];
  for (std::size_t a = 0; a < q.size(); ++a) allowed[a] = (a + size) % 3 != 0;
  const double specials[] = {0.0, -1.0, 1e308, -INFINITY, INFINITY, NAN};
  for (int round = 0; round < 4; ++round) {
    for (std::size_t i = 0; i < raw.size(); ++i) {
      double value = specials[(i + static_cast<std::size_t>(round)) % 6];
      if (size >= 8 && round == 3) std::memcpy(&value, data + (i * 8) % (size - 7), 8);
      raw[i] = value;
    }
    int action = -1;
    if (policy.TryGreedyAction(raw.data(), raw.size(), allowed, q.data(), q.size(), &action,
                               &error)) {
      if (action < 0 || static_cast<std::size_t>(action) >= q.size()) __builtin_trap();
      for (const double value : q) {
        if (!std::isfinite(value)) __builtin_trap();  // load bounds every value
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Exercise(data, size);
  // The same bytes with a correct size field and checksum, so that mutations reach the parser
  // behind the checksum instead of stopping at it.
  if (size >= 32) {
    std::vector<std::uint8_t> sealed(data, data + size);
    for (int i = 0; i < 8; ++i) sealed[16 + i] = static_cast<std::uint8_t>(size >> (8 * i));
    const std::uint64_t hash = headstart::policy::Fnv1a64(sealed.data(), size - 8);
    for (int i = 0; i < 8; ++i) sealed[size - 8 + i] = static_cast<std::uint8_t>(hash >> (8 * i));
    Exercise(sealed.data(), sealed.size());
  }
  return 0;
}
