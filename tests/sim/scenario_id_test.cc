// The scenario table: names round-trip, the paper tests and the E rotation durations are the
// paper's (Section 3), and bad names are errors listing the known ones.
#include "sim/scenario_id.h"

#include <gtest/gtest.h>

#include <string>

#include "core/error.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"

namespace mimu::sim {
namespace {

TEST(SimScenarioIdTest, NamesRoundTripInTableOrder) {
  const auto& table = ScenarioTable();
  ASSERT_EQ(table.size(), ScenarioNames().size());
  for (size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(static_cast<size_t>(table[i].id), i);
    EXPECT_EQ(ScenarioNames()[i], table[i].name);
    EXPECT_EQ(ParseScenario(table[i].name), table[i].id);
    EXPECT_STREQ(ScenarioName(table[i].id), table[i].name);
  }
  EXPECT_FALSE(FindScenario("a").has_value());  // case-sensitive
}

TEST(SimScenarioIdTest, PaperTestsAndTestEDurations) {
  const std::vector<std::string> expected = {"A", "B", "C", "D", "E10", "E30", "E60"};
  EXPECT_EQ(PaperTestNames(), expected);
  EXPECT_EQ(ParsePaperTest("E30"), Scenario::kE30);
  EXPECT_DOUBLE_EQ(InfoOf(Scenario::kE10).e_rotation_s, 10.0);
  EXPECT_DOUBLE_EQ(InfoOf(Scenario::kE30).e_rotation_s, 30.0);
  EXPECT_DOUBLE_EQ(InfoOf(Scenario::kE60).e_rotation_s, 60.0);
  for (Scenario s : {Scenario::kA, Scenario::kB, Scenario::kC, Scenario::kD, Scenario::kCalibration,
                     Scenario::kAlignment}) {
    EXPECT_FALSE(IsTestE(s)) << ScenarioName(s);
  }
  EXPECT_TRUE(IsTestE(Scenario::kE60));
}

TEST(SimScenarioIdTest, UnknownNamesListTheKnownOnes) {
  try {
    ParseScenario("F");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown scenario 'F' (expected one of A, B, C, D, E10, E30, E60, calibration, "
              "alignment)");
  }
  try {
    ParsePaperTest("calibration");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown paper test 'calibration' (known: A, B, C, D, E10, E30, E60)");
  }
}

// The name/JSON edge is the typed path after parsing: same log, same truth.json.
TEST(SimScenarioIdTest, NamedAndTypedRunsAgree) {
  const SimOutput named = RunScenario("B", 4, nlohmann::json{{"rate_hz", 50.0}}, 12.0);
  SimParams p = DefaultSimParams(Scenario::kB);
  p.rate_hz = 50.0;
  const SimOutput typed = RunScenario(Scenario::kB, 4, p, 12.0);
  EXPECT_EQ(named.scenario, Scenario::kB);
  ASSERT_EQ(named.imu.size(), 601);
  EXPECT_TRUE(named.imu.gyr == typed.imu.gyr && named.imu.mag == typed.imu.mag);
  EXPECT_EQ(TruthJson(named).dump(), TruthJson(typed).dump());
  EXPECT_EQ(TruthJson(named)["scenario"], "B");
  // Markers by default exactly where the table says so.
  for (const ScenarioInfo& info : ScenarioTable()) {
    EXPECT_EQ(DefaultSimParams(info.id).mocap.num_markers > 0, info.default_markers) << info.name;
  }
}

}  // namespace
}  // namespace mimu::sim
