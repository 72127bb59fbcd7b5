// Report formatting: intervals, noise, tidy groups, width-limited text, CSV and JSON.

#include "io/report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace headstart::io {
namespace {

TEST(FormatMeanCi, HalfWidthHasTwoDigitsAndTheMeanItsDecimals) {
  EXPECT_EQ(FormatMeanCi(12.04, 1.02), "12.0 ± 1.0");
  EXPECT_EQ(FormatMeanCi(0.6012, 0.0266), "0.601 ± 0.027");
  EXPECT_EQ(FormatMeanCi(137.2, 67.4), "137 ± 67");
  EXPECT_EQ(FormatMeanCi(-2.6, 4.2), "-2.6 ± 4.2");
}

TEST(FormatMeanCi, FloatingPointNoiseIsNoInterval) {
  EXPECT_EQ(FormatMeanCi(17.78, 2.7e-15), "17.78");
  EXPECT_EQ(FormatMeanCi(17.78, 0.0), "17.78");
  EXPECT_EQ(FormatMeanCi(17.78, std::nan("")), "17.78");
  EXPECT_EQ(FormatMeanCi(std::nan(""), 1.0), "-");
}

TEST(FormatInterval, ShowsAsymmetricBoundsRoundedAlike) {
  EXPECT_EQ(FormatInterval(0.6, 0.3126, 0.8318), "0.60 [0.31, 0.83]");
  EXPECT_EQ(FormatInterval(1.0, 1.0, 1.0), "1");
  EXPECT_EQ(FormatInterval(0.5, std::nan(""), 0.7), "0.5");
}

Table LearnersTable() {
  Table t;
  t.columns = {
      {"group", std::vector<std::string>{"scratch", "imitative dribble.beta=0.5 dribble.expert=fsm",
                                         "imitative dribble.beta=1 dribble.expert=rl"}},
      {"seeds", std::vector<std::int64_t>{3, 3, 3}},
      {"final_goal_rate_mean", std::vector<double>{0.5, 0.61, 0.7}},
      {"final_goal_rate_ci95", std::vector<double>{0.1, 0.05, std::nan("")}},
      {"surpassed_expert_mean", std::vector<double>{0.0, 1.0 / 3, 2.0 / 3}},
      {"surpassed_expert_mean_lo", std::vector<double>{0.0, 0.06, 0.21}},
      {"surpassed_expert_mean_hi", std::vector<double>{0.56, 0.79, 0.94}},
      {"paper", std::vector<std::string>{"-", ">20", "13"}}};
  return t;
}

TEST(TidyTable, SplitsTheGroupIntoAgentAndNumericKeyColumns) {
  const Table tidy = TidyTable(LearnersTable());
  ASSERT_EQ(tidy.columns[0].name, "agent");
  EXPECT_EQ(std::get<std::vector<std::string>>(tidy.columns[0].values)[1], "imitative");
  ASSERT_EQ(tidy.columns[1].name, "beta");
  const auto& beta = std::get<std::vector<double>>(tidy.columns[1].values);  // numbers, not text
  EXPECT_TRUE(std::isnan(beta[0]));                                          // scratch has no beta
  EXPECT_EQ(beta[1], 0.5);
  ASSERT_EQ(tidy.columns[2].name, "expert");
  EXPECT_EQ(std::get<std::vector<std::string>>(tidy.columns[2].values)[2], "rl");
  EXPECT_EQ(tidy.Find("group"), nullptr);
  EXPECT_NE(tidy.Find("seeds"), nullptr);
}

// Swept values may hold spaces (edge lists, robots.extra): a value runs to the next " key=".
TEST(ParseGroupLabel, ValuesKeepTheirSpaces) {
  const GroupLabelParts parts = ParseGroupLabel(
      "rl dribble.ball_bearing_edges=-180, -60,  60, 180 robots.extra=robosapien 1.5 -1 180 1 "
      "dribble.beta=0.5");
  EXPECT_EQ(parts.agent, "rl");
  ASSERT_EQ(parts.values.size(), 3u);
  EXPECT_EQ(parts.values[0], std::make_pair(std::string("dribble.ball_bearing_edges"),
                                            std::string("-180, -60,  60, 180")));
  EXPECT_EQ(parts.values[1],
            std::make_pair(std::string("robots.extra"), std::string("robosapien 1.5 -1 180 1")));
  EXPECT_EQ(parts.values[2], std::make_pair(std::string("dribble.beta"), std::string("0.5")));
  EXPECT_EQ(ParseGroupLabel("scratch").agent, "scratch");
  EXPECT_TRUE(ParseGroupLabel("scratch").values.empty());
  // An empty value (robots.extra = "") stays a value.
  const GroupLabelParts empty = ParseGroupLabel("chase robots.extra= physics.hz=100");
  ASSERT_EQ(empty.values.size(), 2u);
  EXPECT_EQ(empty.values[0].second, "");
  EXPECT_EQ(empty.values[1].second, "100");
}

TEST(RenderTable, CsvIsOneHeaderAndTypedFieldsWithEmptyMissingValues) {
  ReportOptions options;
  options.format = ReportFormat::kCsv;
  const std::string csv =
      RenderTable(NamedTable{"dribble_learners", "learners", LearnersTable()}, options);
  std::istringstream lines(csv);
  std::string header, first;
  std::getline(lines, header);
  std::getline(lines, first);
  EXPECT_EQ(header.rfind("agent,beta,expert,seeds,final_goal_rate_mean,final_goal_rate_ci95,", 0),
            0u)
      << header;
  EXPECT_EQ(first, "scratch,,,3,0.5,0.1,0,0,0.56,") << "missing values are empty fields, '-' too";
  EXPECT_EQ(csv.find('#'), std::string::npos);
}

TEST(RenderTable, JsonHasTheStableNameAndTypedValues) {
  ReportOptions options;
  options.format = ReportFormat::kJson;
  const std::string json =
      RenderTable(NamedTable{"dribble_learners", "learners", LearnersTable()}, options);
  EXPECT_NE(json.find("\"name\": \"dribble_learners\""), std::string::npos);
  EXPECT_NE(json.find("\"beta\": 0.5"), std::string::npos) << json;
  EXPECT_NE(json.find("\"beta\": null"), std::string::npos);
  EXPECT_NE(json.find("\"seeds\": 3"), std::string::npos);
  EXPECT_NE(json.find("\"final_goal_rate_ci95\": null"), std::string::npos);
  EXPECT_NE(json.find("\"paper\": \">20\""), std::string::npos);
}

std::size_t LongestLine(const std::string& text) {
  std::istringstream lines(text);
  std::size_t longest = 0;
  for (std::string line; std::getline(lines, line);) {
    std::size_t n = 0;
    for (const unsigned char c : line) n += (c & 0xC0) != 0x80;
    longest = std::max(longest, n);
  }
  return longest;
}

TEST(RenderTable, TextFitsTheWidthAndRepeatsTheGroupInEveryPart) {
  Table wide = LearnersTable();
  for (int i = 0; i < 12; ++i) {
    wide.columns.push_back(
        {"figure_number_" + std::to_string(i) + "_mean", std::vector<double>{1.5, 2.5, 3.5}});
    wide.columns.push_back(
        {"figure_number_" + std::to_string(i) + "_ci95", std::vector<double>{0.25, 0.25, 0.25}});
  }
  ReportOptions options;
  options.width = 80;
  const std::string text =
      RenderTable(NamedTable{"wide",
                             "a wide table with a long title that has to wrap over "
                             "more than one line of eighty characters at least once",
                             wide},
                  options);
  EXPECT_LE(LongestLine(text), 80u) << text;
  EXPECT_NE(text.find("(part 2 of"), std::string::npos) << text;
  // Every part names its rows.
  std::size_t parts = 0;
  for (std::size_t at = text.find("  agent"); at != std::string::npos;
       at = text.find("  agent", at + 1))
    ++parts;
  EXPECT_GE(parts, 2u);
  EXPECT_NE(text.find("1.50 ± 0.25"), std::string::npos);
  EXPECT_NE(text.find("0.33 [0.06, 0.79]"), std::string::npos) << text;
}

TEST(RenderTable, ColumnsKeepsTheGroupAndTheAskedColumns) {
  ReportOptions options;
  options.width = 200;
  options.columns = {"final_goal_rate"};
  const std::string text = RenderTable(NamedTable{"t", "t", LearnersTable()}, options);
  EXPECT_NE(text.find("agent"), std::string::npos);
  EXPECT_NE(text.find("final_goal_rate"), std::string::npos);
  EXPECT_EQ(text.find("surpassed_expert"), std::string::npos);
  EXPECT_EQ(text.find("seeds"), std::string::npos);
}

// A curve's block and episode_end say which row is which: kept like the group, so that a CSV of
// one column still has its x axis.
TEST(RenderTable, ColumnsKeepsTheRowKeysOfACurve) {
  Table curve;
  curve.columns = {{"group", std::vector<std::string>{"scratch", "scratch"}},
                   {"block", std::vector<std::int64_t>{0, 1}},
                   {"episode_end", std::vector<std::int64_t>{10, 20}},
                   {"seeds", std::vector<std::int64_t>{2, 2}},
                   {"goal_rate", std::vector<double>{0.25, 0.5}}};
  for (const ReportFormat format : {ReportFormat::kText, ReportFormat::kCsv}) {
    ReportOptions options;
    options.width = 200;
    options.format = format;
    options.columns = {"goal_rate"};
    const std::string text = RenderTable(NamedTable{"c", "c", curve}, options);
    EXPECT_NE(text.find("block"), std::string::npos) << text;
    EXPECT_NE(text.find("episode_end"), std::string::npos) << text;
    EXPECT_NE(text.find("goal_rate"), std::string::npos) << text;
    EXPECT_EQ(text.find("seeds"), std::string::npos) << text;
  }
}

// A text key (the duel's opponent) says which row is which too.
TEST(RenderTable, ColumnsKeepsATextKey) {
  Table cross;
  cross.columns = {{"group", std::vector<std::string>{"scratch", "scratch"}},
                   {"opponent", std::vector<std::string>{"fsm", "rl"}},
                   {"seeds", std::vector<std::int64_t>{2, 2}},
                   {"win_rate", std::vector<double>{0.25, 0.5}}};
  ReportOptions options;
  options.width = 200;
  options.format = ReportFormat::kCsv;
  options.columns = {"win_rate"};
  EXPECT_EQ(RenderTable(NamedTable{"x", "x", cross}, options),
            "agent,opponent,win_rate\nscratch,fsm,0.25\nscratch,rl,0.5\n");
}

TEST(ParseReportFormat, UnknownFormatNamesTheAllowedOnes) {
  try {
    ParseReportFormat("xml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("text, markdown, csv, json"), std::string::npos);
  }
}

}  // namespace
}  // namespace headstart::io
