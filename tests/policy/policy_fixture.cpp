// Writes what the standalone robot_policy test runs on: a synthetic results.h5, the policies
// exported from it by the farm's writer, observation files and the answers the farm's own classes
// give for them (policy_fixture OUT_DIR).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "io/policy_file.hpp"
#include "learn/action_selection.hpp"
#include "synthetic_results.hpp"

namespace {

using namespace headstart;

std::string Number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string Line(const std::vector<double>& raw) {
  std::string text;
  for (const double v : raw) {
    if (!text.empty()) text += ' ';
    text += Number(v);
  }
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: policy_fixture OUT_DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const testing::TabularJob tabular = testing::MakeTabularJob(31);
  const testing::FourierJob fourier = testing::MakeFourierJob(32);
  const testing::FourierJob full = testing::MakeFourierJob(33, learn::FourierSet::kFull);
  const std::string results = (dir / "results.h5").string();
  testing::WriteSyntheticResults(results, tabular, fourier, full);
  io::ExportPolicy(results, tabular.id, (dir / "tabular.policy").string());
  io::ExportPolicy(results, fourier.id, (dir / "fourier.policy").string());

  // Tabular: exact expected lines (greedy name and Q values as robot_policy prints them); every
  // third line restricts the allowed actions.
  std::ofstream obs(dir / "tabular_obs.txt"), expected(dir / "tabular_expected.txt");
  obs << "# ball_bearing ball_distance goal_bearing [| allowed actions]\n\n";
  RandomStream random(34);
  int n = 0;
  for (const auto& raw : testing::TabularObservations(tabular, 200, 35)) {
    const int state = tabular.encoding.Encode(raw);
    learn::ActionMask mask = learn::AllowAll(static_cast<int>(tabular.actions.size()));
    obs << Line(raw);
    if (++n % 3 == 0) {
      do {
        for (std::size_t a = 0; a < mask.size(); ++a) mask[a] = random.Bernoulli(0.5);
      } while (learn::CountAllowed(mask) == 0);
      // Names after spaces, or every sixth line after commas ("| a,b, c").
      obs << " |";
      const bool commas = n % 6 == 0;
      bool first = true;
      for (std::size_t a = 0; a < mask.size(); ++a) {
        if (!mask[a]) continue;
        obs << (commas && !first ? (a % 2 ? ", " : ",") : " ") << tabular.actions[a];
        first = false;
      }
    }
    obs << "\n";
    expected << tabular.actions[static_cast<std::size_t>(tabular.table.ArgMax(state, mask))];
    for (const double q : tabular.table.Values(state)) expected << " " << Number(q);
    expected << "\n";
  }

  // Fourier: the farm's greedy action, for observations not within rounding of a tie.
  std::ofstream fourier_obs(dir / "fourier_obs.txt"),
      fourier_expected(dir / "fourier_expected_actions.txt");
  for (const auto& raw : testing::FourierObservations(fourier, 200, 36)) {
    const VecX values = fourier.q.Values(fourier.basis.Evaluate(fourier.encoding.Apply(raw)));
    const int best = learn::SelectGreedy(values, learn::AllowAll(static_cast<int>(values.size())));
    bool near_tie = false;
    for (Eigen::Index a = 0; a < values.size(); ++a)
      near_tie |= a != best && values[best] - values[a] < 1e-9;
    if (near_tie) continue;
    fourier_obs << Line(raw) << "\n";
    fourier_expected << fourier.actions[static_cast<std::size_t>(best)] << "\n";
  }

  // A damaged copy: one flipped bit in the values.
  std::ifstream in(dir / "tabular.policy", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x01);
  std::ofstream(dir / "corrupt.policy", std::ios::binary) << bytes;

  // Lines robot_policy must reject (exit 3): a NUL byte inside a number, a number beyond the
  // double range; the good lines around them must still be answered.
  std::string nul_line = "0.1 0.5";
  nul_line += '\0';
  nul_line += "7 0.2\n";
  std::ofstream(dir / "nul_obs.txt", std::ios::binary) << "0.1 0.5 0.2\n"
                                                       << nul_line << "0.1 1e999 0.2\n"
                                                       << "0.1 0.5 0.2\n";
  // A 300 MB file that starts like a policy (sparse: nothing is written).
  { std::ofstream(dir / "huge.policy", std::ios::binary) << "HSPOLICY"; }
  std::filesystem::resize_file(dir / "huge.policy", 300'000'000);
  return 0;
}
