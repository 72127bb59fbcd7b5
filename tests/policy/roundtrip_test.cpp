// The robot-side reader (include/headstart/policy.hpp) against the farm: a policy exported from a
// results.h5 must map raw observations to the same states and give the same Q values and greedy
// actions as learn::TabularQ / learn::LinearQ + FourierBasis + the encodings; every kind of damage
// to the file must be a PolicyError.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "headstart/policy.hpp"
#include "io/policy_file.hpp"
#include "learn/action_selection.hpp"
#include "synthetic_results.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;
using policy::Policy;
using policy::PolicyError;

std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("headstart_policy_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<unsigned char> ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

class RoundTrip : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = Dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    results_ = (dir_ / "results.h5").string();
    WriteSyntheticResults(results_, tabular_, fourier_, full_);
  }
  std::string Export(const std::string& job) {
    const std::string out = (dir_ / (job + ".policy")).string();
    io::ExportPolicy(results_, job, out);
    return out;
  }

  TabularJob tabular_ = MakeTabularJob(11);
  FourierJob fourier_ = MakeFourierJob(12);
  FourierJob full_ = MakeFourierJob(13, learn::FourierSet::kFull);
  fs::path dir_;
  std::string results_;
};

learn::ActionMask RandomMask(RandomStream& random, std::size_t actions) {
  learn::ActionMask mask(actions);
  do {
    for (std::size_t a = 0; a < actions; ++a) mask[a] = random.Bernoulli(0.6);
  } while (learn::CountAllowed(mask) == 0);
  return mask;
}

TEST_F(RoundTrip, TabularStatesValuesAndGreedyActionsEqualTheFarmsBitForBit) {
  const Policy p = Policy::Load(Export(tabular_.id));
  EXPECT_EQ(p.kind(), policy::Kind::kTabular);
  EXPECT_EQ(p.robot(), "robosapien");
  EXPECT_EQ(p.task(), "dribble");
  EXPECT_EQ(p.job(), tabular_.id);
  EXPECT_EQ(p.actions(), tabular_.actions);
  ASSERT_EQ(p.states(), static_cast<std::uint64_t>(tabular_.encoding.states()));
  ASSERT_EQ(p.inputs(), 3u);
  EXPECT_EQ(p.dimensions()[1].name, "ball_distance");
  EXPECT_TRUE(p.dimensions()[1].has_not_seen_bin);

  RandomStream random(5);
  int ties = 0, not_seen = 0;
  for (const auto& raw : TabularObservations(tabular_, 3000, 21)) {
    const int state = tabular_.encoding.Encode(raw);
    ASSERT_EQ(p.State(raw), state);
    const VecX farm = tabular_.table.Values(state);
    const std::vector<double> q = p.QValues(raw);
    ASSERT_EQ(q.size(), static_cast<std::size_t>(farm.size()));
    for (std::size_t a = 0; a < q.size(); ++a)
      ASSERT_EQ(Bits(q[a]), Bits(farm[static_cast<Eigen::Index>(a)]));
    ASSERT_EQ(p.Visits(state), tabular_.table.StateVisits(state));
    const learn::ActionMask all = learn::AllowAll(static_cast<int>(q.size()));
    ASSERT_EQ(p.GreedyAction(raw), tabular_.table.ArgMax(state, all));
    const learn::ActionMask mask = RandomMask(random, q.size());
    ASSERT_EQ(p.GreedyAction(raw, mask), tabular_.table.ArgMax(state, mask));
    ties += farm[1] == farm[3] ? 1 : 0;
    not_seen += std::isnan(raw[0]) ? 1 : 0;
  }
  EXPECT_GT(ties, 100);  // the comparison covered tie-breaking
  EXPECT_GT(not_seen, 100);
  // Every state, through its representative observation.
  for (int s = 0; s < tabular_.encoding.states(); ++s) {
    ASSERT_EQ(p.State(tabular_.encoding.Representatives(s)), s);
  }
}

TEST_F(RoundTrip, FourierEncodingAndFeaturesAreBitEqualAndQValuesAgreeTo1e12) {
  for (const FourierJob* job : {&fourier_, &full_}) {
    SCOPED_TRACE(job->id);
    const Policy p = Policy::Load(Export(job->id));
    EXPECT_EQ(p.kind(), policy::Kind::kFourier);
    EXPECT_EQ(p.robot(), "kidsize");
    EXPECT_EQ(p.task(), "head_actuation");
    EXPECT_EQ(p.actions(), job->actions);
    EXPECT_EQ(p.order(), job->basis.order());
    EXPECT_EQ(p.features(), static_cast<std::size_t>(job->basis.size()));
    EXPECT_EQ(p.fourier_set(), job->basis.set() == learn::FourierSet::kFull
                                   ? policy::FourierSet::kFull
                                   : policy::FourierSet::kDecoupled);
    RandomStream random(6);
    int bit_equal_q = 0, compared_greedy = 0, total = 0;
    for (const auto& raw : FourierObservations(*job, 2000, 22)) {
      const VecX x = job->encoding.Apply(raw);
      const std::vector<double> encoded = p.Encode(raw);
      for (std::size_t i = 0; i < encoded.size(); ++i)
        ASSERT_EQ(Bits(encoded[i]), Bits(x[static_cast<Eigen::Index>(i)]));
      const VecX phi = job->basis.Evaluate(x);
      const std::vector<double> features = p.Features(raw);
      ASSERT_EQ(features.size(), static_cast<std::size_t>(phi.size()));
      for (std::size_t f = 0; f < features.size(); ++f) {
        ASSERT_EQ(Bits(features[f]), Bits(phi[static_cast<Eigen::Index>(f)])) << "feature " << f;
      }
      const VecX farm = job->q.Values(phi);
      const std::vector<double> q = p.QValues(raw);
      bool all_equal = true;
      for (std::size_t a = 0; a < q.size(); ++a) {
        // The farm sums with Eigen's vectorised product, the header in feature order: the sums may
        // differ in the last bits, bounded relative to sum |w phi|.
        const auto row = static_cast<Eigen::Index>(a);
        const double scale =
            1.0 + (job->q.weights().row(row).transpose().array() * phi.array()).abs().sum();
        ASSERT_NEAR(q[a], farm[row], 1e-12 * scale);
        all_equal = all_equal && Bits(q[a]) == Bits(farm[row]);
      }
      bit_equal_q += all_equal ? 1 : 0;
      ++total;
      // Greedy actions agree wherever the farm's choice is not within rounding of a tie.
      const learn::ActionMask mask = RandomMask(random, q.size());
      const int farm_greedy = learn::SelectGreedy(farm, mask);
      double gap = std::numeric_limits<double>::infinity();
      for (std::size_t a = 0; a < q.size(); ++a) {
        if (mask[a] && static_cast<int>(a) != farm_greedy)
          gap = std::min(gap, farm[farm_greedy] - farm[static_cast<Eigen::Index>(a)]);
      }
      if (gap > 1e-9) {
        ASSERT_EQ(p.GreedyAction(raw, mask), farm_greedy);
        ++compared_greedy;
      }
    }
    EXPECT_GT(compared_greedy, total * 9 / 10);
    RecordProperty(job->id + "_bit_equal_q_fraction",
                   std::to_string(bit_equal_q) + "/" + std::to_string(total));
  }
}

TEST_F(RoundTrip, HeaderAndFarmReaderSeeTheSameFile) {
  for (const std::string& id : {tabular_.id, fourier_.id}) {
    const std::string path = Export(id);
    const io::PolicyData data = io::ReadPolicyFile(path);
    const Policy p = Policy::Load(path);
    EXPECT_EQ(p.actions(), data.actions);
    EXPECT_EQ(p.robot(), data.robot);
    ASSERT_EQ(p.dimensions().size(), data.encoding.names.size());
    for (std::size_t i = 0; i < data.encoding.names.size(); ++i)
      EXPECT_EQ(p.dimensions()[i].name, data.encoding.names[i]);
    const auto bytes = ReadAll(path);
    EXPECT_EQ(io::Fnv1a64(bytes.data(), bytes.size() - 8),
              policy::Fnv1a64(bytes.data(), bytes.size() - 8));
  }
}

TEST(PolicyChecksum, IsFnv1a64AsDocumented) {
  // Published FNV-1a 64 test vectors.
  EXPECT_EQ(policy::Fnv1a64(nullptr, 0), 0xcbf29ce484222325ULL);
  const unsigned char a[] = {'a'};
  EXPECT_EQ(policy::Fnv1a64(a, 1), 0xaf63dc4c8601ec8cULL);
  const std::string foobar = "foobar";
  EXPECT_EQ(policy::Fnv1a64(reinterpret_cast<const unsigned char*>(foobar.data()), foobar.size()),
            0x85944171f73967e8ULL);
}

// ---- corruption ----------------------------------------------------------------------------

void PutU32(std::vector<unsigned char>& bytes, std::size_t at, std::uint32_t value) {
  for (int i = 0; i < 4; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(value >> (8 * i));
}
void PutU64(std::vector<unsigned char>& bytes, std::size_t at, std::uint64_t value) {
  for (int i = 0; i < 8; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(value >> (8 * i));
}
// Recomputes the trailing checksum so that only the field under test is wrong.
void Reseal(std::vector<unsigned char>& bytes) {
  PutU64(bytes, bytes.size() - 8, policy::Fnv1a64(bytes.data(), bytes.size() - 8));
}

std::string ErrorOf(const std::vector<unsigned char>& bytes) {
  try {
    Policy::FromBytes(bytes, "test.policy");
  } catch (const PolicyError& error) {
    return error.what();
  }
  return "";
}

class Corruption : public RoundTrip {
 protected:
  void SetUp() override {
    RoundTrip::SetUp();
    tabular_bytes_ = ReadAll(Export(tabular_.id));
    fourier_bytes_ = ReadAll(Export(fourier_.id));
    // Offset of the action count: after the header and four strings (robot, task, job and the
    // provenance, empty here: the synthetic results file records none).
    actions_at_ = 24 + 4 + std::string("robosapien").size() + 4 + std::string("dribble").size() +
                  4 + tabular_.id.size() + 4;
  }
  std::vector<unsigned char> tabular_bytes_, fourier_bytes_;
  std::size_t actions_at_ = 0;
};

TEST_F(Corruption, IntactFilesLoad) {
  EXPECT_EQ(ErrorOf(tabular_bytes_), "");
  EXPECT_EQ(ErrorOf(fourier_bytes_), "");
}

TEST_F(Corruption, WrongMagicVersionChecksumAndSizeAreNamed) {
  auto bytes = tabular_bytes_;
  bytes[0] = 'X';
  EXPECT_NE(ErrorOf(bytes).find("not a headstart policy file"), std::string::npos)
      << ErrorOf(bytes);

  bytes = tabular_bytes_;
  PutU32(bytes, 8, 3);
  EXPECT_NE(ErrorOf(bytes).find("format version 3 is not supported"), std::string::npos)
      << ErrorOf(bytes);
  Reseal(bytes);
  EXPECT_NE(ErrorOf(bytes).find("format version 3 is not supported"), std::string::npos)
      << ErrorOf(bytes);
  PutU32(bytes, 8, 0);
  Reseal(bytes);
  EXPECT_NE(ErrorOf(bytes).find("format version 0 is not supported"), std::string::npos)
      << ErrorOf(bytes);

  for (const std::size_t at : {std::size_t{30}, tabular_bytes_.size() / 2,
                               tabular_bytes_.size() - 9, tabular_bytes_.size() - 1}) {
    bytes = tabular_bytes_;
    bytes[at] ^= 0x10;
    EXPECT_NE(ErrorOf(bytes).find("checksum mismatch"), std::string::npos)
        << at << ": " << ErrorOf(bytes);
  }

  bytes = tabular_bytes_;
  bytes.push_back(0);
  EXPECT_NE(ErrorOf(bytes).find("trailing bytes"), std::string::npos) << ErrorOf(bytes);

  bytes = fourier_bytes_;
  PutU32(bytes, 12, 9);
  Reseal(bytes);
  EXPECT_NE(ErrorOf(bytes).find("unknown policy kind 9"), std::string::npos) << ErrorOf(bytes);
}

TEST_F(Corruption, EveryTruncationIsRejected) {
  for (const auto* full : {&tabular_bytes_, &fourier_bytes_}) {
    for (std::size_t size = 0; size < full->size(); ++size) {
      const std::vector<unsigned char> bytes(full->begin(),
                                             full->begin() + static_cast<std::ptrdiff_t>(size));
      const std::string error = ErrorOf(bytes);
      ASSERT_FALSE(error.empty()) << size;
      if (size >= 8) {
        ASSERT_NE(error.find("truncated"), std::string::npos) << size << ": " << error;
      }
    }
  }
}

TEST_F(Corruption, AbsurdCountsAndBadValuesFailClearlyEvenWithAValidChecksum) {
  struct Case {
    std::string name;
    std::function<void(std::vector<unsigned char>&)> damage;
    std::string expected;
  };
  const std::size_t at = actions_at_;
  // Layout after the action count: 5 action strings, then the dimension count.
  std::size_t dims_at = at + 4;
  for (const auto& a : tabular_.actions) dims_at += 4 + a.size();
  const std::size_t first_dim = dims_at + 4;
  const std::size_t encoder_at = first_dim + 4 + std::string("ball_bearing").size();
  const std::size_t edges_at = encoder_at + 8;  // after the encoder and not-seen flag
  const std::size_t q_at =
      tabular_bytes_.size() - 8 - 8 * static_cast<std::size_t>(tabular_.encoding.states()) -
      8 * static_cast<std::size_t>(tabular_.encoding.states()) * tabular_.actions.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t nan_bits = 0;
  std::memcpy(&nan_bits, &nan, sizeof nan_bits);
  const std::vector<Case> cases = {
      {"huge action count", [&](auto& b) { PutU32(b, at, 0xffffffffu); }, "truncated or corrupt"},
      {"zero actions", [&](auto& b) { PutU32(b, at, 0); }, "at least one action"},
      {"huge string", [&](auto& b) { PutU32(b, 24, 0x7fffffffu); }, "truncated or corrupt"},
      {"huge dimension count", [&](auto& b) { PutU32(b, dims_at, 0xfffffff0u); },
       "truncated or corrupt"},
      {"unknown encoder", [&](auto& b) { PutU32(b, encoder_at, 7); }, "unknown encoder 7"},
      {"squash in a table", [&](auto& b) { PutU32(b, encoder_at, 2); }, "does not fit a tabular"},
      {"not-seen flag", [&](auto& b) { PutU32(b, encoder_at + 4, 5); }, "not-seen flag"},
      {"huge edge count", [&](auto& b) { PutU32(b, edges_at, 0xffffffffu); },
       "truncated or corrupt"},
      {"one edge", [&](auto& b) { PutU32(b, edges_at, 1); }, ""},  // any clear error
      {"descending edges", [&](auto& b) { PutU64(b, edges_at + 4, Bits(1.0)); },
       "strictly ascending"},
      {"NaN edge", [&](auto& b) { PutU64(b, edges_at + 4, nan_bits); }, "not a finite number"},
      {"state count", [&](auto& b) { PutU64(b, q_at - 8, 0xffffffffffULL); }, "does not match"},
      {"NaN Q value", [&](auto& b) { PutU64(b, q_at + 8 * 7, nan_bits); }, "not a finite number"},
      {"infinite Q value",
       [&](auto& b) { PutU64(b, q_at, Bits(std::numeric_limits<double>::infinity())); },
       "not a finite number"},
      {"negative visits", [&](auto& b) { PutU64(b, b.size() - 16, ~std::uint64_t{0}); },
       "negative"},
  };
  for (const Case& c : cases) {
    auto bytes = tabular_bytes_;
    c.damage(bytes);
    Reseal(bytes);
    const std::string error = ErrorOf(bytes);
    EXPECT_FALSE(error.empty()) << c.name;
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.name << ": " << error;
    EXPECT_NE(error.find("test.policy"), std::string::npos) << c.name << ": " << error;
  }
  // Fourier fields: the basis block sits right before the weights.
  const std::size_t weights_bytes =
      8 * fourier_.actions.size() * static_cast<std::size_t>(fourier_.basis.size());
  const std::size_t features_at = fourier_bytes_.size() - 8 - weights_bytes - 8;
  const std::size_t tau_at = features_at - 8, order_at = tau_at - 4, set_at = order_at - 4;
  const std::vector<Case> fourier_cases = {
      {"feature count", [&](auto& b) { PutU64(b, features_at, 0xffffffffffffULL); },
       "does not match"},
      {"zero order", [&](auto& b) { PutU32(b, order_at, 0); }, "order"},
      {"huge order", [&](auto& b) { PutU32(b, order_at, 0xfffffff0u); }, ""},
      {"negative tau", [&](auto& b) { PutU64(b, tau_at, Bits(-1.0)); }, "tau"},
      {"unknown set", [&](auto& b) { PutU32(b, set_at, 3); }, "unknown Fourier set 3"},
      {"NaN weight", [&](auto& b) { PutU64(b, features_at + 8 + 8 * 40, nan_bits); },
       "not a finite number"},
  };
  for (const Case& c : fourier_cases) {
    auto bytes = fourier_bytes_;
    c.damage(bytes);
    Reseal(bytes);
    const std::string error = ErrorOf(bytes);
    EXPECT_FALSE(error.empty()) << c.name;
    EXPECT_NE(error.find(c.expected), std::string::npos) << c.name << ": " << error;
  }
}

TEST_F(Corruption, RandomDamageWithAValidChecksumLoadsOrThrowsPolicyError) {
  // Whatever a buggy writer could produce: the reader either accepts a self-consistent file or
  // throws PolicyError; anything else (another exception, a crash) fails the test.
  RandomStream random(99);
  for (int trial = 0; trial < 3000; ++trial) {
    auto bytes = trial % 2 ? tabular_bytes_ : fourier_bytes_;
    const int flips = 1 + static_cast<int>(random.Index(4));
    for (int f = 0; f < flips; ++f) {
      // Mostly in the first few hundred bytes, where counts and encodings live.
      const std::size_t limit =
          random.Bernoulli(0.8) ? std::min<std::size_t>(400, bytes.size() - 8) : bytes.size() - 8;
      bytes[16 + random.Index(limit - 16)] = static_cast<unsigned char>(random.Index(256));
    }
    Reseal(bytes);
    try {
      const Policy p = Policy::FromBytes(bytes, "fuzz.policy");
      EXPECT_GE(p.actions().size(), 1u);
    } catch (const PolicyError&) {
    }
  }
}

TEST_F(RoundTrip, BadObservationsAndMasksThrowPolicyError) {
  const Policy table = Policy::Load(Export(tabular_.id));
  const Policy head = Policy::Load(Export(fourier_.id));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(table.QValues({0.0, 1.0}), PolicyError);       // too few values
  EXPECT_THROW(table.QValues({0.0, 1.0, nan}), PolicyError);  // goal bearing has no not-seen bin
  EXPECT_NO_THROW(table.QValues({nan, nan, 0.0}));
  EXPECT_THROW(table.GreedyAction({0.0, 1.0, 0.0}, {false, false, false, false, false}),
               PolicyError);
  EXPECT_THROW(table.GreedyAction({0.0, 1.0, 0.0}, {true, false}), PolicyError);
  EXPECT_THROW(table.Features({0.0, 1.0, 0.0}), PolicyError);           // not a Fourier policy
  EXPECT_THROW(head.State(std::vector<double>(10, 1.0)), PolicyError);  // not a table
  std::vector<double> raw(10, 1.0);
  raw[4] = nan;
  EXPECT_THROW(head.QValues(raw), PolicyError);
  EXPECT_THROW(Policy::Load((dir_ / "missing.policy").string()), PolicyError);
  EXPECT_THROW(Policy::Load(dir_.string()), PolicyError);  // a directory
}

}  // namespace
}  // namespace headstart::testing
