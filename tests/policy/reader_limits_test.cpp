// Limits of the robot-side reader (include/headstart/policy.hpp): memory bounded by the file, an
// allocation-free control loop, files sized before they are read, degenerate values, names a
// robot cannot type, NaN in Greedy, and the error-code API. Every global allocation is counted.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <new>

#include "core/error.hpp"
#include "headstart/policy.hpp"
#include "io/policy_file.hpp"

namespace {

// Allocation accounting: a size header in front of every block.
struct Tally {
  bool on = false;
  std::size_t live = 0, peak = 0, count = 0;
};
Tally g_tally;
constexpr std::size_t kHeader = 16;

void* Allocate(std::size_t size) {
  auto* block = static_cast<unsigned char*>(std::malloc(size + kHeader));
  if (block == nullptr) throw std::bad_alloc();
  std::memcpy(block, &size, sizeof size);
  if (g_tally.on) {
    g_tally.live += size;
    g_tally.peak = std::max(g_tally.peak, g_tally.live);
    ++g_tally.count;
  }
  return block + kHeader;
}
void Release(void* pointer) {
  if (pointer == nullptr) return;
  auto* block = static_cast<unsigned char*>(pointer) - kHeader;
  std::size_t size = 0;
  std::memcpy(&size, block, sizeof size);
  if (g_tally.on) g_tally.live -= std::min(size, g_tally.live);
  std::free(block);
}

}  // namespace

void* operator new(std::size_t size) { return Allocate(size); }
void* operator new[](std::size_t size) { return Allocate(size); }
void operator delete(void* pointer) noexcept { Release(pointer); }
void operator delete[](void* pointer) noexcept { Release(pointer); }
void operator delete(void* pointer, std::size_t) noexcept { Release(pointer); }
void operator delete[](void* pointer, std::size_t) noexcept { Release(pointer); }

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;
using policy::Policy;
using policy::PolicyError;

// Counts the allocations of `body` (peak bytes alive above the start, number of blocks).
template <typename Body>
Tally Measure(Body body) {
  g_tally = Tally{};
  g_tally.on = true;
  body();
  g_tally.on = false;
  return g_tally;
}

void PutU64(std::vector<unsigned char>& bytes, std::size_t at, std::uint64_t value) {
  for (int i = 0; i < 8; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(value >> (8 * i));
}
void PutF64(std::vector<unsigned char>& bytes, std::size_t at, double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  PutU64(bytes, at, bits);
}
void Reseal(std::vector<unsigned char>& bytes) {
  PutU64(bytes, bytes.size() - 8, policy::Fnv1a64(bytes.data(), bytes.size() - 8));
}
std::string ErrorOf(const std::vector<unsigned char>& bytes) {
  Policy p;
  std::string error;
  return p.TryFromBytes(bytes.data(), bytes.size(), &error, "test.policy") ? "" : error;
}
// Replaces the first occurrence of `from` by `to` (same length) and reseals the checksum.
std::vector<unsigned char> Patched(std::vector<unsigned char> bytes, const std::string& from,
                                   const std::string& to) {
  const auto at = std::search(bytes.begin(), bytes.end(), from.begin(), from.end());
  EXPECT_NE(at, bytes.end()) << from;
  std::copy(to.begin(), to.end(), at);
  Reseal(bytes);
  return bytes;
}

io::PolicyData Table() {
  io::PolicyData p;
  p.kind = io::PolicyData::Kind::kTabular;
  p.actions = {"go", "gp", "stop"};
  p.encoding.names = {"xa", "xb"};
  p.encoding.bins = {{{0.0, 1.0, 2.0}, true}, {{-1.0, 0.0, 1.0}, false}};
  p.q = MatX::Zero(6, 3);
  for (Eigen::Index s = 0; s < 6; ++s) p.q(s, s % 3) = 1.0 + static_cast<double>(s);
  p.visits = {1, 2, 3, 4, 5, 6};
  return p;
}

// A full basis of order 3 in 8 dimensions: 4^8 = 65536 features, 1 MB of weights.
io::PolicyData FullBasis() {
  io::PolicyData p;
  p.kind = io::PolicyData::Kind::kFourier;
  p.actions = {"left", "right"};
  p.encoding.names = {"d0", "d1", "d2", "d3", "d4", "d5", "d6", "d7"};
  p.encoding.squashes.assign(8, {learn::SquashEncoder::Kind::kGrowth, 1.0, 0.5, 0.0});
  p.basis = learn::FourierSet::kFull;
  p.order = 3;
  p.tau = 1.0;
  p.weights = MatX::Zero(2, 65536);
  for (Eigen::Index f = 0; f < 65536; ++f) {
    p.weights(0, f) = std::sin(static_cast<double>(f));
    p.weights(1, f) = std::cos(static_cast<double>(f));
  }
  return p;
}

io::PolicyData Decoupled() {
  io::PolicyData p;
  p.kind = io::PolicyData::Kind::kFourier;
  p.actions = {"left", "right"};
  p.encoding.names = {"d0", "d1"};
  p.encoding.squashes = {{learn::SquashEncoder::Kind::kSigmoid, 1.0, 2.0, 0.5},
                         {learn::SquashEncoder::Kind::kGrowth, 1.0, 0.5, 0.0}};
  p.basis = learn::FourierSet::kDecoupled;
  p.order = 4;
  p.tau = 1.0;
  p.weights = MatX::Constant(2, 9, 0.25);
  p.weights(1, 3) = -2.0;
  return p;
}

TEST(ReaderMemory, LoadedPolicyHoldsAtMostTheFileSizeAndTheControlLoopAllocatesNothing) {
  for (const io::PolicyData& data : {Table(), FullBasis(), Decoupled()}) {
    const std::vector<unsigned char> bytes = io::EncodePolicy(data);
    SCOPED_TRACE(bytes.size());
    Policy p;
    const Tally load = Measure([&] { ASSERT_TRUE(p.TryFromBytes(bytes.data(), bytes.size())); });
    EXPECT_LE(load.peak, bytes.size() + 64 * 1024) << "bytes alive while loading";
    std::vector<double> raw(p.inputs(), 0.4), q(p.actions().size());
    const bool allowed[3] = {false, true, true};
    int action = -1;
    const Tally loop = Measure([&] {
      for (int i = 0; i < 3; ++i) {
        raw[0] = 0.3 * i;
        ASSERT_TRUE(
            p.TryGreedyAction(raw.data(), raw.size(), allowed, q.data(), q.size(), &action));
        p.QValues(raw.data(), raw.size(), q.data(), q.size());
        action = p.Greedy(q.data(), q.size(), allowed);
      }
    });
    EXPECT_EQ(loop.count, 0u) << "allocations in the control loop";
    const int expected = q.size() == 2 || q[1] >= q[2] ? 1 : 2;
    EXPECT_EQ(action, expected);
  }
}

TEST(ReaderMemory, PointerOverloadsAgreeWithTheVectorApi) {
  for (const io::PolicyData& data : {Table(), FullBasis(), Decoupled()}) {
    const std::vector<unsigned char> bytes = io::EncodePolicy(data);
    const Policy p = Policy::FromBytes(static_cast<const void*>(bytes.data()), bytes.size());
    std::vector<double> raw(p.inputs(), 0.7), q(p.actions().size());
    p.QValues(raw.data(), raw.size(), q.data(), q.size());
    EXPECT_EQ(q, p.QValues(raw));
    EXPECT_EQ(p.Greedy(q.data(), q.size()), p.Greedy(q));
    if (p.kind() == policy::Kind::kFourier) {
      std::vector<double> phi(p.features());
      ASSERT_TRUE(p.TryFeatures(raw.data(), raw.size(), phi.data(), phi.size()));
      EXPECT_EQ(phi, p.Features(raw));
      // A buffer too small is an error, not an overflow.
      std::string error;
      EXPECT_FALSE(p.TryQValues(raw.data(), raw.size(), q.data(), 1, &error));
      EXPECT_NE(error.find("room for 1"), std::string::npos) << error;
    }
  }
}

TEST(ReaderMemory, FullBasisFeaturesMatchTheFarmsBasis) {
  const io::PolicyData data = FullBasis();
  const Policy p = Policy::FromBytes(io::EncodePolicy(data));
  const learn::FourierBasis basis(8, 3, 1.0, learn::FourierSet::kFull);
  const std::vector<double> raw = {0.1, 0.9, 2.0, 0.0, 5.0, 0.3, 0.6, 1.2};
  VecX x(8);
  for (Eigen::Index i = 0; i < 8; ++i)
    x[i] = data.encoding.squashes[0].Apply(raw[static_cast<std::size_t>(i)]);
  const VecX phi = basis.Evaluate(x);
  const std::vector<double> features = p.Features(raw);
  ASSERT_EQ(features.size(), static_cast<std::size_t>(phi.size()));
  for (std::size_t f = 0; f < features.size(); ++f) {
    ASSERT_EQ(features[f], phi[static_cast<Eigen::Index>(f)]) << f;
  }
}

TEST(ReaderFiles, DevicesAndHugeFilesAreRefusedBeforeReading) {
  const fs::path dir = fs::temp_directory_path() / "headstart_reader_limits";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path junk = dir / "junk.policy";
  { std::ofstream(junk) << "HSPOLICY"; }
  fs::resize_file(junk, 300'000'000);  // sparse: nothing is written
  for (const std::string& path : {std::string("/dev/zero"), junk.string(), dir.string()}) {
    Policy p;
    const Tally tally = Measure([&] { EXPECT_THROW(p = Policy::Load(path), PolicyError); });
    EXPECT_LT(tally.peak, 64 * 1024u) << path << " was read";
    std::string error;
    EXPECT_FALSE(p.TryLoad(path, &error));
    EXPECT_NE(error.find(path), std::string::npos) << error;
    EXPECT_FALSE(p.loaded());
  }
  std::string error;
  Policy p;
  EXPECT_FALSE(p.TryLoad(junk.string(), &error));
  EXPECT_NE(error.find("more than a policy file may hold"), std::string::npos) << error;
  EXPECT_FALSE(p.TryLoad("/dev/zero", &error));
  EXPECT_NE(error.find("not a regular file"), std::string::npos) << error;
  // The farm's reader (inspect, export checks) refuses them the same way.
  EXPECT_THROW(io::ReadPolicyFile("/dev/zero"), InputError);
  EXPECT_THROW(io::ReadPolicyFile(junk.string()), InputError);
  fs::remove_all(dir);
}

TEST(ReaderValues, DegenerateTausAndOverflowingWeightsAreRefusedAtLoad) {
  const std::vector<unsigned char> good = io::EncodePolicy(Decoupled());
  ASSERT_EQ(ErrorOf(good), "");
  // Layout from the end: checksum, 2 x 9 weights, feature count, tau.
  const std::size_t tau_at = good.size() - 8 - 8 * 18 - 8 - 8;
  for (const double tau : {5e-324, 1e-310, 1e301, -1.0, 0.0}) {
    auto bytes = good;
    PutF64(bytes, tau_at, tau);
    Reseal(bytes);
    EXPECT_NE(ErrorOf(bytes).find("Fourier tau must be"), std::string::npos) << tau;
  }
  auto bytes = good;
  PutF64(bytes, tau_at + 16, 1e308);
  PutF64(bytes, tau_at + 24, 1e308);
  Reseal(bytes);
  EXPECT_NE(ErrorOf(bytes).find("could overflow"), std::string::npos) << ErrorOf(bytes);
  // A squash with a subnormal tau (first dimension's tau follows its name and encoder).
  bytes = good;
  const std::string name = "d0";
  const auto at = std::search(bytes.begin(), bytes.end(), name.begin(), name.end()) - bytes.begin();
  PutF64(bytes, static_cast<std::size_t>(at) + 2 + 4, 5e-324);
  Reseal(bytes);
  EXPECT_NE(ErrorOf(bytes).find("tau must be a normal positive number"), std::string::npos)
      << ErrorOf(bytes);
}

TEST(ReaderNames, DuplicateAndUntypeableNamesAreRefusedByReaderAndExport) {
  const std::vector<unsigned char> good = io::EncodePolicy(Table());
  ASSERT_EQ(ErrorOf(good), "");
  EXPECT_NE(ErrorOf(Patched(good, "gp", "go")).find("'go' is used twice"), std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "xb", "xa")).find("'xa' is used twice"), std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "gp", "g ")).find("contains a space"), std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "gp", "g|")).find("contains '|'"), std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "xb", std::string("x\0", 2))).find("not printable"),
            std::string::npos);
  for (const std::vector<std::string>& actions :
       std::vector<std::vector<std::string>>{{"go", "go", "stop"},
                                             {"go", "a b", "stop"},
                                             {"go", "a|b", "stop"},
                                             {"go", std::string("a\0", 2), "c"}}) {
    io::PolicyData data = Table();
    data.actions = actions;
    EXPECT_THROW(io::EncodePolicy(data), InputError);
  }
  io::PolicyData data = Table();
  data.encoding.names = {"xa", "xa"};
  EXPECT_THROW(io::EncodePolicy(data), InputError);
}

TEST(ReaderNames, LabelsAndProvenanceAreUtf8TextWithoutControlCharacters) {
  io::PolicyData data = Table();
  data.robot = "robosapien";
  data.task = "dribble";
  data.job = "dribble-rl-s00";
  data.provenance = "git_commit = abc\n";
  const std::vector<unsigned char> good = io::EncodePolicy(data);
  ASSERT_EQ(ErrorOf(good), "");
  // Same-length patches of a checksummed file: a terminal escape, a forged line, bad UTF-8.
  EXPECT_NE(ErrorOf(Patched(good, "robosapien", "robo\x1b[31mn")).find("robot contains a control"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "dribble-rl-s00", "dribble\nfake00")).find("job id contains"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "dribble-rl", "dribble-\xff\xfe")).find("is not UTF-8"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Patched(good, "abc\n", "abcd")).find("does not end its last line"),
            std::string::npos);
  // UTF-8 text is fine, and what the reader refuses the writer refuses too.
  data.robot =
      "r\xc3\xb6"
      "bot";
  EXPECT_EQ(ErrorOf(io::EncodePolicy(data)), "");
  for (const std::string& bad :
       {std::string("a\tb"), std::string("\xc0\xaf"), std::string("x\x7f")}) {
    io::PolicyData copy = Table();
    copy.task = bad;
    EXPECT_THROW(io::EncodePolicy(copy), InputError) << bad;
  }
}

TEST(ReaderGreedy, NanLosesWhereverItStands) {
  const Policy p = Policy::FromBytes(io::EncodePolicy(Table()));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p.Greedy({nan, 1.0, 0.0}), 1);
  EXPECT_EQ(p.Greedy({1.0, nan, 0.0}), 0);
  EXPECT_EQ(p.Greedy({0.0, 1.0, nan}), 1);
  EXPECT_EQ(p.Greedy({nan, -std::numeric_limits<double>::infinity(), nan}), 1);
  EXPECT_EQ(p.Greedy({nan, nan, nan}), 0);
  EXPECT_EQ(p.Greedy({nan, nan, 2.0}, {true, true, false}), 0);
}

TEST(ReaderErrorCodes, DefaultPolicyAndFailedLoadsReportWithoutThrowing) {
  Policy p;
  EXPECT_FALSE(p.loaded());
  double q[3] = {};
  int state = -1, action = -1;
  std::string error;
  EXPECT_FALSE(p.TryQValues(q, 0, q, 3, &error));
  EXPECT_NE(error.find("no policy is loaded"), std::string::npos) << error;
  EXPECT_FALSE(p.TryState(q, 0, &state, nullptr));  // no message wanted: still no crash
  EXPECT_FALSE(p.TryGreedy(q, 3, nullptr, &action, &error));
  EXPECT_FALSE(p.TryFromBytes(nullptr, 0, &error, "empty"));
  EXPECT_NE(error.find("empty: not a headstart policy file"), std::string::npos) << error;

  const std::vector<unsigned char> bytes = io::EncodePolicy(Table());
  ASSERT_TRUE(p.TryFromBytes(bytes.data(), bytes.size(), &error));
  const double raw[2] = {1.5, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_FALSE(p.TryState(raw, 2, &state, &error));  // xb has no not-seen bin
  EXPECT_NE(error.find("'xb' is NaN"), std::string::npos) << error;
  const double seen[2] = {std::numeric_limits<double>::quiet_NaN(), 0.5};
  ASSERT_TRUE(p.TryState(seen, 2, &state, &error));
  EXPECT_EQ(state, 2 * 2 + 1);  // not-seen bin of xa, bin 1 of xb
  // A failed load leaves the policy empty, not half-filled.
  std::vector<unsigned char> damaged = bytes;
  damaged[30] ^= 1;
  EXPECT_FALSE(p.TryFromBytes(damaged.data(), damaged.size(), &error));
  EXPECT_FALSE(p.loaded());
  EXPECT_EQ(p.dimensions().size(), 0u);
}

}  // namespace
}  // namespace headstart::testing
