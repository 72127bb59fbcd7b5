// Policy files on the farm side: export from results.h5 jobs, byte-exact round trips through
// EncodePolicy / DecodePolicy, atomic writes, and every kind of bad input as an InputError naming
// the file and the problem.

#include "io/policy_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "../policy/synthetic_results.hpp"
#include "core/error.hpp"
#include "io/provenance.hpp"

namespace headstart::testing {
namespace {

namespace fs = std::filesystem;

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("headstart_policy_io_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::uint8_t> ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

void WriteAll(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
}

std::string InputErrorOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

#define EXPECT_INPUT_ERROR(action, ...)                                                           \
  do {                                                                                            \
    const std::string message_ = InputErrorOf([&] { action; });                                   \
    EXPECT_FALSE(message_.empty()) << #action " did not throw InputError";                        \
    for (const std::string& part_ : std::vector<std::string>{__VA_ARGS__}) {                      \
      EXPECT_NE(message_.find(part_), std::string::npos) << "'" << part_ << "' in: " << message_; \
    }                                                                                             \
  } while (false)

class PolicyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = Dir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    results_ = (dir_ / "results.h5").string();
    WriteSyntheticResults(results_, tabular_, fourier_, full_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  // Rewrites one attribute or dataset of the results file.
  void Edit(const std::function<void(io::H5File&)>& edit) {
    io::H5File file(results_, io::H5File::Mode::kReadWrite);
    edit(file);
    file.Close();
  }

  TabularJob tabular_ = MakeTabularJob(1);
  FourierJob fourier_ = MakeFourierJob(2);
  FourierJob full_ = MakeFourierJob(3, learn::FourierSet::kFull);
  fs::path dir_;
  std::string results_;
};

TEST_F(PolicyFileTest, TabularJobExportsItsValuesVisitsEncodingAndNames) {
  const io::PolicyData p = io::PolicyFromResults(results_, tabular_.id);
  EXPECT_EQ(p.kind, io::PolicyData::Kind::kTabular);
  EXPECT_EQ(p.robot, "robosapien");
  EXPECT_EQ(p.task, "dribble");
  EXPECT_EQ(p.job, tabular_.id);
  EXPECT_EQ(p.actions, tabular_.actions);
  EXPECT_EQ(p.encoding.names, tabular_.names);
  ASSERT_EQ(p.encoding.bins.size(), 3u);
  EXPECT_EQ(p.encoding.bins[0].edges, tabular_.encoding.encoders()[0].edges);
  EXPECT_TRUE(p.encoding.bins[1].has_not_seen_bin);
  EXPECT_FALSE(p.encoding.bins[2].has_not_seen_bin);
  EXPECT_EQ(p.q, tabular_.table.values());
  EXPECT_EQ(p.visits, tabular_.table.state_visits());
}

TEST_F(PolicyFileTest, FourierJobsExportWeightsBasisAndSquashes) {
  for (const FourierJob* job : {&fourier_, &full_}) {
    const io::PolicyData p = io::PolicyFromResults(results_, job->id);
    EXPECT_EQ(p.kind, io::PolicyData::Kind::kFourier);
    EXPECT_EQ(p.robot, "kidsize");
    EXPECT_EQ(p.task, "head_actuation");
    EXPECT_EQ(p.basis, job->basis.set());
    EXPECT_EQ(p.order, job->basis.order());
    EXPECT_EQ(p.tau, job->basis.tau());
    EXPECT_EQ(p.weights, job->q.weights());
    ASSERT_EQ(p.encoding.squashes.size(), job->encoding.dims.size());
    for (std::size_t i = 0; i < job->encoding.dims.size(); ++i) {
      EXPECT_EQ(p.encoding.squashes[i].kind, job->encoding.dims[i].kind);
      EXPECT_EQ(p.encoding.squashes[i].a, job->encoding.dims[i].a);
      EXPECT_EQ(p.encoding.squashes[i].b, job->encoding.dims[i].b);
    }
  }
}

TEST_F(PolicyFileTest, EncodeDecodeRoundTripsExactlyAndEncodingIsDeterministic) {
  for (const std::string& id : {tabular_.id, fourier_.id, full_.id}) {
    const io::PolicyData p = io::PolicyFromResults(results_, id);
    const std::vector<std::uint8_t> bytes = io::EncodePolicy(p);
    const io::PolicyData back = io::DecodePolicy(bytes, "x.policy");
    EXPECT_EQ(io::EncodePolicy(back), bytes) << id;
    EXPECT_EQ(back.q, p.q);
    EXPECT_EQ(back.weights, p.weights);
    EXPECT_EQ(back.visits, p.visits);
    // The size field and the checksum are where the format says.
    std::uint64_t size = 0, checksum = 0;
    for (int i = 7; i >= 0; --i) size = (size << 8) | bytes[16 + static_cast<std::size_t>(i)];
    for (int i = 7; i >= 0; --i)
      checksum = (checksum << 8) | bytes[bytes.size() - 8 + static_cast<std::size_t>(i)];
    EXPECT_EQ(size, bytes.size());
    EXPECT_EQ(checksum, io::Fnv1a64(bytes.data(), bytes.size() - 8));
    EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 8), "HSPOLICY");
  }
}

TEST_F(PolicyFileTest, ExportWritesAtomicallyAndReplacesAnOldFile) {
  const fs::path out = dir_ / "expert.policy";
  WriteAll(out, {1, 2, 3});
  io::ExportPolicy(results_, tabular_.id, out.string());
  EXPECT_TRUE(io::IsPolicyFile(out.string()));
  EXPECT_EQ(io::ReadPolicyFile(out.string()).q, tabular_.table.values());
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
  // A failed export leaves the old file alone.
  const auto before = ReadAll(out);
  EXPECT_INPUT_ERROR(io::ExportPolicy(results_, "nope", out.string()), "nope");
  EXPECT_EQ(ReadAll(out), before);
  EXPECT_FALSE(io::IsPolicyFile(results_));
  EXPECT_FALSE(io::IsPolicyFile((dir_ / "missing").string()));
}

TEST_F(PolicyFileTest, UnknownJobListsJobsThatExist) {
  EXPECT_INPUT_ERROR(io::PolicyFromResults(results_, "dribble-q-s9"), results_,
                     "no job 'dribble-q-s9'", tabular_.id, fourier_.id);
  EXPECT_INPUT_ERROR(io::PolicyFromResults(results_, ""), "no job");
  EXPECT_INPUT_ERROR(io::PolicyFromResults(results_, "head-rl-s0/fourier"), "no job");
}

TEST_F(PolicyFileTest, JobWithoutValuesNamesTheJobAndWhatItHolds) {
  EXPECT_INPUT_ERROR(io::PolicyFromResults(results_, "head-uniform-s0"), "head-uniform-s0",
                     "no learned values", "curves", "uniform");
}

TEST_F(PolicyFileTest, MissingOrNonResultsFilesAreInputErrors) {
  EXPECT_INPUT_ERROR(io::PolicyFromResults((dir_ / "missing.h5").string(), "x"), "missing.h5");
  const fs::path text = dir_ / "notes.txt";
  std::ofstream(text) << "hello\n";
  EXPECT_INPUT_ERROR(io::PolicyFromResults(text.string(), "x"), "notes.txt");
  EXPECT_INPUT_ERROR(io::ReadPolicyFile(text.string()), "notes.txt", "not a headstart policy file");
  EXPECT_INPUT_ERROR(io::ReadPolicyFile((dir_ / "missing.policy").string()), "missing.policy");
  EXPECT_INPUT_ERROR(io::ReadPolicyFile(dir_.string()), "directory");
  EXPECT_INPUT_ERROR(io::ExportPolicy(results_, tabular_.id, results_), "results file itself");
  EXPECT_INPUT_ERROR(io::ExportPolicy(results_, tabular_.id, dir_.string()), "directory");
  EXPECT_INPUT_ERROR(io::ExportPolicy(results_, tabular_.id, "/nonexistent-dir/x.policy"),
                     "/nonexistent-dir/x.policy");
}

TEST_F(PolicyFileTest, InconsistentJobsAreRefusedWithTheReason) {
  const std::string q = "/jobs/" + tabular_.id + "/q";
  const std::string f = "/jobs/" + fourier_.id + "/fourier";
  struct Case {
    std::string name;
    std::string job;
    std::function<void(io::H5File&)> edit;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"table rows",
       tabular_.id,
       [&](io::H5File& h) { h.WriteMatrix(q + "/q", MatX::Zero(7, 5)); },
       {"q/q is 7 x 5", "120 states"}},
      {"action count",
       tabular_.id,
       [&](io::H5File& h) { h.SetAttribute(q, "actions", std::string("a,b")); },
       {"2 actions"}},
      {"empty action",
       tabular_.id,
       [&](io::H5File& h) { h.SetAttribute(q, "actions", std::string("a,,b")); },
       {"empty action name"}},
      {"visits",
       tabular_.id,
       [&](io::H5File& h) {
         h.WriteInts(q + "/visits", {1, 2});
       },
       {"visits", "2 entries"}},
      {"negative visits",
       tabular_.id,
       [&](io::H5File& h) {
         std::vector<std::int64_t> v(120, 1);
         v[3] = -1;
         h.WriteInts(q + "/visits", v);
       },
       {"negative"}},
      {"NaN value",
       tabular_.id,
       [&](io::H5File& h) {
         MatX values = tabular_.table.values();
         values(4, 2) = std::nan("");
         h.WriteMatrix(q + "/q", values);
       },
       {"Q(4, 2) is not finite"}},
      {"bad encoding",
       tabular_.id,
       [&](io::H5File& h) { h.SetAttribute(q, "state_encoding", std::string("bins x 2 1\n")); },
       {"state_encoding", "ascending"}},
      {"squashes in a table",
       tabular_.id,
       [&](io::H5File& h) { h.SetAttribute(q, "state_encoding", std::string("growth x 10 1\n")); },
       {"bins"}},
      {"both groups",
       tabular_.id,
       [&](io::H5File& h) { h.CreateGroup("/jobs/" + tabular_.id + "/fourier"); },
       {"both"}},
      {"weights shape",
       fourier_.id,
       [&](io::H5File& h) { h.WriteMatrix(f + "/weights", MatX::Zero(5, 300)); },
       {"weights is 5 x 300", "301 features"}},
      {"coefficients",
       fourier_.id,
       [&](io::H5File& h) {
         MatX c = fourier_.basis.coefficients();
         c(5, 0) = 2.5;
         h.WriteMatrix(f + "/coefficients", c);
       },
       {"coefficients", "decoupled basis of order 30"}},
      {"basis name",
       fourier_.id,
       [&](io::H5File& h) { h.SetAttribute(f, "basis", std::string("radial")); },
       {"radial", "decoupled, full"}},
      {"order", fourier_.id, [&](io::H5File& h) { h.SetAttribute(f, "order", 2.5); }, {"order"}},
      {"tau", fourier_.id, [&](io::H5File& h) { h.SetAttribute(f, "tau", -1.0); }, {"tau"}},
      {"bins in a basis",
       fourier_.id,
       [&](io::H5File& h) { h.SetAttribute(f, "state_encoding", std::string("bins x 0 1\n")); },
       {"sigmoid/growth"}},
      {"actions not text",
       fourier_.id,
       [&](io::H5File& h) { h.SetAttribute(f, "actions", std::int64_t{3}); },
       {"actions", "not a string"}},
      {"infinite weight",
       fourier_.id,
       [&](io::H5File& h) {
         MatX w = fourier_.q.weights();
         w(1, 7) = std::numeric_limits<double>::infinity();
         h.WriteMatrix(f + "/weights", w);
       },
       {"weight(1, 7) is not finite"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    WriteSyntheticResults(results_, tabular_, fourier_, full_);
    Edit(c.edit);
    const std::string message = InputErrorOf([&] { io::PolicyFromResults(results_, c.job); });
    ASSERT_FALSE(message.empty());
    EXPECT_NE(message.find(results_), std::string::npos) << message;
    for (const auto& part : c.parts)
      EXPECT_NE(message.find(part), std::string::npos) << part << " in: " << message;
  }
}

TEST_F(PolicyFileTest, DecoderRejectsDamageAndTruncation) {
  const std::vector<std::uint8_t> good =
      io::EncodePolicy(io::PolicyFromResults(results_, fourier_.id));
  auto reseal = [](std::vector<std::uint8_t>& b) {
    const std::uint64_t h = io::Fnv1a64(b.data(), b.size() - 8);
    for (int i = 0; i < 8; ++i)
      b[b.size() - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(h >> (8 * i));
  };
  auto bytes = good;
  bytes[3] = 'x';
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "a.policy",
                     "not a headstart policy file");
  bytes = good;
  bytes[8] = 9;
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "format version 9");
  bytes = good;
  bytes[good.size() / 2] ^= 0x80;
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "checksum mismatch");
  bytes = good;
  bytes.push_back(0);
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "trailing bytes");
  for (std::size_t size = 8; size < good.size(); size += 7) {
    const std::vector<std::uint8_t> part(good.begin(),
                                         good.begin() + static_cast<std::ptrdiff_t>(size));
    EXPECT_INPUT_ERROR(io::DecodePolicy(part, "a.policy"), "truncated");
  }
  // A huge action count behind a valid checksum: a clear error, not an allocation.
  bytes = good;
  const std::size_t at =
      24 + 4 + 7 + 4 + std::string("head_actuation").size() + 4 + fourier_.id.size();
  for (int i = 0; i < 4; ++i) bytes[at + static_cast<std::size_t>(i)] = 0xff;
  reseal(bytes);
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "truncated or corrupt", "4294967295");
}

TEST_F(PolicyFileTest, EncoderRefusesInvalidPolicies) {
  io::PolicyData p = io::PolicyFromResults(results_, tabular_.id);
  io::PolicyData bad = p;
  bad.actions.clear();
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "action");
  bad = p;
  bad.q(0, 0) = std::nan("");
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "not finite");
  bad = p;
  bad.visits.pop_back();
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "visit counts");
  bad = p;
  bad.encoding.names.pop_back();
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "names");
  io::PolicyData f = io::PolicyFromResults(results_, fourier_.id);
  bad = f;
  bad.order = 0;
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "order");
  bad = f;
  bad.encoding.squashes[2].a = -1.0;
  EXPECT_INPUT_ERROR(io::EncodePolicy(bad), "a must be positive");
  EXPECT_INPUT_ERROR(io::WritePolicyFile((dir_ / "bad.policy").string(), bad),
                     "a must be positive");
  EXPECT_FALSE(fs::exists(dir_ / "bad.policy"));
}

TEST_F(PolicyFileTest, InspectDescribesKindRobotActionsEncodingAndValues) {
  const fs::path table = dir_ / "t.policy", head = dir_ / "h.policy";
  io::ExportPolicy(results_, tabular_.id, table.string());
  io::ExportPolicy(results_, fourier_.id, head.string());
  const std::string t = io::InspectPolicyText(table.string());
  for (const std::string part :
       {"headstart policy, format version 2", "tabular", "robosapien", "dribble", "walk_slow",
        "ball_distance: 4 bins, edges 0 0.35 1 20, NaN = not seen", "120 states x 5 actions",
        "visits"}) {
    EXPECT_NE(t.find(part), std::string::npos) << part << " in:\n" << t;
  }
  const std::string h = io::InspectPolicyText(head.string());
  for (const std::string part :
       {"Fourier", "kidsize", "head_actuation", "post1", "goal_a_distance: sigmoid", "b 4",
        "priority_ball: growth", "decoupled, order 30, tau 10, 301 features"}) {
    EXPECT_NE(h.find(part), std::string::npos) << part << " in:\n" << h;
  }
  const std::string r = io::ExportableJobsText(results_);
  EXPECT_NE(r.find(tabular_.id + ": tabular Q, 120 states x 5 actions"), std::string::npos) << r;
  EXPECT_NE(r.find(fourier_.id + ": Fourier linear Q, 5 actions x 301 features"), std::string::npos)
      << r;
  EXPECT_EQ(r.find("head-uniform-s0"), std::string::npos) << r;
}

// An imitative learner acted by its Q mixed with the expert's, the FSM expert by its hand-coded
// rules: their files hold other values than what the report scored, and say so.
TEST_F(PolicyFileTest, AgentsThatDidNotActByTheirValuesSaySo) {
  EXPECT_NE(io::ActedByNote("dribble", "imitative").find("lambda Q + (1 - lambda) Qhat"),
            std::string::npos);
  EXPECT_NE(io::ActedByNote("dribble", "fsm").find("dribble.fsm_values"), std::string::npos);
  EXPECT_NE(io::ActedByNote("duel", "fsm").find("off-policy"), std::string::npos);
  // The duel report has no expert_weight_final; its imitative_vs_scratch exports the imitative one.
  EXPECT_EQ(io::ActedByNote("duel", "imitative").find("expert_weight_final"), std::string::npos);
  EXPECT_NE(io::ActedByNote("duel", "imitative_vs_scratch").find("lambda Q"), std::string::npos);
  for (const std::string agent : {"rl", "scratch", "qinit", "selfplay", ""})
    EXPECT_EQ(io::ActedByNote("dribble", agent), "") << agent;
  for (const std::string agent : {"uniform", "motivated", "fsm", "imitative"})
    EXPECT_EQ(io::ActedByNote("head_actuation", agent), "") << agent;
  Edit([&](io::H5File& file) {
    file.SetAttribute("/jobs/" + tabular_.id, "agent", std::string("imitative"));
  });
  const std::string listing = io::ExportableJobsText(results_);
  EXPECT_NE(listing.find("(agent imitative)\n      note: its own Q"), std::string::npos) << listing;
  EXPECT_EQ(io::ActedByNoteOfJob(results_, tabular_.id), io::ActedByNote("dribble", "imitative"));
  EXPECT_EQ(io::ActedByNoteOfJob(results_, "no-such-job"), "");
}

TEST_F(PolicyFileTest, ExportCarriesTheProvenanceOfTheRunThatLearnedTheValues) {
  // Without /provenance in the results file the policy says it has none.
  EXPECT_TRUE(io::PolicyFromResults(results_, tabular_.id).provenance.empty());
  io::Provenance provenance;
  provenance.build = {{"git_commit", "0123abcd"}, {"git_dirty", "false"}, {"host", "field-pc"}};
  provenance.files.push_back({"config", "configs/a b.ini", std::string(64, 'e')});
  Edit([&](io::H5File& file) { io::WriteProvenance(file, provenance); });
  const fs::path path = dir_ / "t.policy";
  io::ExportPolicy(results_, tabular_.id, path.string());
  const io::PolicyData read = io::ReadPolicyFile(path.string());
  EXPECT_EQ(read.format_version, 2u);
  EXPECT_EQ(read.provenance, io::ProvenanceText(provenance));
  EXPECT_EQ(io::ParseProvenanceText(read.provenance, "t.policy"), provenance);
  const std::string text = io::InspectPolicyText(path.string());
  for (const std::string& part : std::vector<std::string>{
           "provenance of the run that learned it", "    git_commit = 0123abcd",
           "    file config " + std::string(64, 'e') + " configs/a b.ini"}) {
    EXPECT_NE(text.find(part), std::string::npos) << part << " in:\n" << text;
  }
}

TEST_F(PolicyFileTest, ProvenanceWithControlCharactersOrTooLongIsRefusedByWriterAndReader) {
  io::PolicyData p = io::PolicyFromResults(results_, tabular_.id);
  p.provenance = std::string("host = a\x01b\n");
  EXPECT_INPUT_ERROR(io::EncodePolicy(p), "provenance contains a control character");
  p.provenance = std::string(65537, 'x');
  EXPECT_INPUT_ERROR(io::EncodePolicy(p), "provenance is longer than 65536 bytes");
  // A file whose provenance passes the checksum but holds a control character.
  p.provenance = "host = aab\n";
  std::vector<std::uint8_t> bytes = io::EncodePolicy(p);
  const std::string text(bytes.begin(), bytes.end());
  bytes[text.find("aab") + 1] = 0x07;
  const std::uint64_t h = io::Fnv1a64(bytes.data(), bytes.size() - 8);
  for (int i = 0; i < 8; ++i)
    bytes[bytes.size() - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(h >> (8 * i));
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "a.policy"), "a.policy",
                     "provenance contains a control character");
}

TEST_F(PolicyFileTest, VersionOneFilesWithoutProvenanceStillLoad) {
  const io::PolicyData p = io::PolicyFromResults(results_, fourier_.id);
  std::vector<std::uint8_t> bytes = io::EncodePolicy(p);
  // Version 1 is version 2 without the provenance string (here empty: its 4-byte length 0)
  // after the three strings robot, task and job id.
  std::size_t at = 24;
  for (int s = 0; s < 3; ++s) {
    std::uint32_t length = 0;
    std::memcpy(&length, bytes.data() + at, 4);
    at += 4 + length;
  }
  bytes.erase(bytes.begin() + static_cast<std::ptrdiff_t>(at),
              bytes.begin() + static_cast<std::ptrdiff_t>(at + 4));
  bytes[8] = 1;
  const std::uint64_t size = bytes.size();
  for (int i = 0; i < 8; ++i)
    bytes[16 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(size >> (8 * i));
  const std::uint64_t h = io::Fnv1a64(bytes.data(), bytes.size() - 8);
  for (int i = 0; i < 8; ++i)
    bytes[bytes.size() - 8 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(h >> (8 * i));
  const io::PolicyData old = io::DecodePolicy(bytes, "old.policy");
  EXPECT_EQ(old.format_version, 1u);
  EXPECT_TRUE(old.provenance.empty());
  EXPECT_EQ(old.weights, p.weights);
  EXPECT_EQ(old.actions, p.actions);
  const fs::path path = dir_ / "old.policy";
  WriteAll(path, bytes);
  EXPECT_NE(io::InspectPolicyText(path.string()).find("format version 1"), std::string::npos);
  EXPECT_NE(io::InspectPolicyText(path.string()).find("provenance: none (format version 1"),
            std::string::npos);
  bytes[8] = 3;  // a version from the future
  EXPECT_INPUT_ERROR(io::DecodePolicy(bytes, "new.policy"), "format version 3",
                     "knows versions 1 to 2");
}

}  // namespace
}  // namespace headstart::testing
