// The raw-log reader: every format rule of the issue, and every bad input named with its line.
#include <gtest/gtest.h>

#include <string>

#include "concal/analytic/errors.hpp"
#include "concal/fit/raw_log.hpp"

namespace {

using concal::InputError;
using concal::fit::parse_point_table;
using concal::fit::parse_raw_log;
using concal::fit::read_raw_log;

TEST(RawLog, ReadsSiCommaSeparated) {
  const auto log = parse_raw_log("time_s,speed_rps,torque_Nm\n0,0.5,1.0\n0.1,0.5,1.5\n", "a.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_DOUBLE_EQ(log.time_s[1], 0.1);
  EXPECT_DOUBLE_EQ(log.speed_rps[0], 0.5);
  EXPECT_DOUBLE_EQ(log.torque_Nm[1], 1.5);
  EXPECT_EQ(log.line[1], 3);
  EXPECT_TRUE(log.warnings.empty());
}

TEST(RawLog, ConvertsUnitsInEverySpelling) {
  struct Case {
    const char* header;
    double time, speed, torque;  // SI values of the row "2,30,1500"
  };
  const Case cases[] = {
      {"Time (s),Speed (rpm),Torque (mNm)", 2, 0.5, 1.5},
      {"time [ms],speed [rev/s],torque [N·m]", 0.002, 30, 1500},
      {"TIME_MIN,SPEED_RPS,TORQUE_NM", 120, 30, 1500},
      {"t (s),Rotational speed (rad/s),Torque (N.m)", 2, 30 / (2 * 3.141592653589793), 1500},
      {"time(s),rotation_speed(rpm),torque(mN·m)", 2, 0.5, 1.5},
      {"Time [s], Speed [ rpm ], Torque [N m], Temperature [C]", 2, 0.5, 1500},
      {"time (s),speed (1/min),torque (N-m)", 2, 0.5, 1500},
      {"time (s),speed (r/min),torque (Nmm)", 2, 0.5, 1.5},
  };
  for (const Case& c : cases) {
    // A second row with another torque: a log of one constant torque is rejected on purpose.
    // The temperature column's rows have its cell (a row longer than the header is refused).
    const bool four = std::string(c.header).find("Temperature") != std::string::npos;
    const auto log = parse_raw_log(std::string(c.header) + (four ? "\n2,30,1500,20\n3,30,1600,20\n"
                                                                 : "\n2,30,1500\n3,30,1600\n"),
                                   "u.csv");
    ASSERT_EQ(log.size(), 2u) << c.header;
    EXPECT_NEAR(log.time_s[0], c.time, 1e-12) << c.header;
    EXPECT_NEAR(log.speed_rps[0], c.speed, 1e-12) << c.header;
    EXPECT_NEAR(log.torque_Nm[0], c.torque, 1e-12) << c.header;
  }
}

TEST(RawLog, SemicolonWithDecimalCommaTabCommentsBomCrlf) {
  const auto semi = parse_raw_log(
      "# exported by a rheometer\n\nTime [s];Speed [rpm];Torque [Nm]\n0,5;33,0;2,25\n"
      "# a comment inside\n1,0;33,0;2,5\n",
      "s.csv");
  ASSERT_EQ(semi.size(), 2u);
  EXPECT_DOUBLE_EQ(semi.time_s[0], 0.5);
  EXPECT_DOUBLE_EQ(semi.speed_rps[0], 0.55);
  EXPECT_DOUBLE_EQ(semi.torque_Nm[1], 2.5);
  EXPECT_EQ(semi.line[1], 6);

  const auto tab = parse_raw_log(
      "\xEF\xBB\xBFtime_s\tspeed_rps\ttorque_Nm\r\n0\t0.1\t1\r\n1\t0.1\t2\r\n", "t.tsv");
  ASSERT_EQ(tab.size(), 2u);
  EXPECT_DOUBLE_EQ(tab.torque_Nm[1], 2.0);
  // Tab-separated exports from European locales use a decimal comma too.
  const auto tab_comma =
      parse_raw_log("time_s\tspeed_rps\ttorque_Nm\n0,5\t0,1\t1,25\n1,5\t0,1\t2\n", "tc.tsv");
  EXPECT_DOUBLE_EQ(tab_comma.time_s[0], 0.5);
  EXPECT_DOUBLE_EQ(tab_comma.torque_Nm[0], 1.25);
}

TEST(RawLog, MissingUnitsAreSiWithWarning) {
  const auto log = parse_raw_log("time,speed,torque\n0,0.5,1\n1,0.5,2\n", "n.csv");
  EXPECT_EQ(log.warnings.size(), 3u);
  EXPECT_NE(log.warnings[1].find("rev/s"), std::string::npos);
}

TEST(RawLog, PointTablesNeedNoTime) {
  const auto table = parse_point_table("speed_rps,torque_Nm\n0.55,4.5\n0.475,4.4\n", "p.csv");
  ASSERT_EQ(table.size(), 2u);
  EXPECT_TRUE(table.time_s.empty());
  EXPECT_DOUBLE_EQ(table.speed_rps[1], 0.475);
}

// Each bad input: the message names the file, the line where there is one, and the problem.
struct BadInput {
  const char* name;
  const char* text;
  const char* expected;  // a fragment of the message
};

void PrintTo(const BadInput& input, std::ostream* os) {
  *os << input.name;
}

class RawLogErrors : public testing::TestWithParam<BadInput> {};

TEST_P(RawLogErrors, NameFileLineAndProblem) {
  const BadInput& c = GetParam();
  try {
    parse_raw_log(c.text, "bad.csv");
    FAIL() << c.name << ": no error raised";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos)
        << c.name << ": got '" << e.what() << "'";
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllCases, RawLogErrors,
    testing::Values(
        BadInput{"empty", "", "bad.csv: the file is empty"},
        BadInput{"only_comments", "# nothing\n\n", "only comments"},
        BadInput{"no_header", "0,0.5,1\n1,0.5,2\n", "bad.csv:1: no header row"},
        BadInput{"missing_column", "time_s,speed_rps,force_N\n0,1,1\n",
                 "bad.csv:1: no torque column"},
        BadInput{"unknown_unit", "time_s,speed_rps,torque_kNm\n0,1,1\n", "unknown unit 'kNm'"},
        BadInput{"unknown_unit_paren", "time (h),speed_rps,torque_Nm\n0,1,1\n", "unknown unit 'h'"},
        BadInput{"duplicate", "time_s,speed_rps,torque_Nm,torque (mNm)\n0,1,1,1\n",
                 "two torque columns"},
        BadInput{"non_numeric", "time_s,speed_rps,torque_Nm\n0,0.5,1\n1,0.5,abc\n",
                 "bad.csv:3: torque_Nm value 'abc' is not a number"},
        BadInput{"empty_cell", "time_s,speed_rps,torque_Nm\n0,,1\n",
                 "bad.csv:2: speed_rps value '' is not a number"},
        BadInput{"nan", "time_s,speed_rps,torque_Nm\n0,0.5,nan\n",
                 "bad.csv:2: torque_Nm value 'nan' is not finite"},
        BadInput{"inf", "time_s,speed_rps,torque_Nm\n0,inf,1\n",
                 "bad.csv:2: speed_rps value 'inf' is not finite"},
        BadInput{"short_row", "time_s,speed_rps,torque_Nm\n0,0.5\n", "bad.csv:2: 2 cells"},
        BadInput{"time_not_increasing", "time_s,speed_rps,torque_Nm\n0,0.5,1\n1,0.5,2\n1,0.5,3\n",
                 "bad.csv:4: time 1 s does not increase"},
        BadInput{"no_rows", "time_s,speed_rps,torque_Nm\n# no data\n", "no data rows"},
        BadInput{"no_rotation", "time_s,speed_rps,torque_Nm\n0,0,1\n1,0,2\n", "no rotation"},
        BadInput{"constant_torque", "time_s,speed_rps,torque_Nm\n0,0.5,1\n1,0.3,1\n",
                 "the torque is constant"}),
    [](const testing::TestParamInfo<BadInput>& param_info) {
      return std::string(param_info.param.name);
    });

TEST(RawLog, MissingFileIsAnError) {
  try {
    read_raw_log("/nonexistent/log.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/log.csv: cannot open"), std::string::npos);
  }
}

}  // namespace
