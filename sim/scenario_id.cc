#include "sim/scenario_id.h"

#include <glog/logging.h>

#include "core/error.h"

namespace mimu::sim {
namespace {

// The rotation at P2 of tests E10/E30/E60, s (Section 3.5: 10, 30 and 60 s).
constexpr double kE10RotationS = 10.0;
constexpr double kE30RotationS = 30.0;
constexpr double kE60RotationS = 60.0;

std::string JoinNames(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

std::vector<std::string> NamesOf(const std::vector<Scenario>& ids) {
  std::vector<std::string> names;
  for (Scenario s : ids) names.emplace_back(ScenarioName(s));
  return names;
}

}  // namespace

const std::vector<ScenarioInfo>& ScenarioTable() {
  static const std::vector<ScenarioInfo> kTable = {
      // id, name, paper test, E rotation s, default markers
      {Scenario::kA, "A", true, 0.0, true},
      {Scenario::kB, "B", true, 0.0, false},
      {Scenario::kC, "C", true, 0.0, false},
      {Scenario::kD, "D", true, 0.0, false},
      {Scenario::kE10, "E10", true, kE10RotationS, false},
      {Scenario::kE30, "E30", true, kE30RotationS, false},
      {Scenario::kE60, "E60", true, kE60RotationS, false},
      {Scenario::kCalibration, "calibration", false, 0.0, false},
      {Scenario::kAlignment, "alignment", false, 0.0, true},
  };
  return kTable;
}

const ScenarioInfo& InfoOf(Scenario s) {
  // The table lists the scenarios in enum order, so the enum value is the row.
  const std::vector<ScenarioInfo>& table = ScenarioTable();
  const size_t row = static_cast<size_t>(s);
  CHECK_LT(row, table.size());
  CHECK(table[row].id == s) << "ScenarioTable() is not in enum order";
  return table[row];
}

const char* ScenarioName(Scenario s) { return InfoOf(s).name; }

const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const ScenarioInfo& info : ScenarioTable()) names.emplace_back(info.name);
    return names;
  }();
  return kNames;
}

std::optional<Scenario> FindScenario(const std::string& name) {
  for (const ScenarioInfo& info : ScenarioTable()) {
    if (name == info.name) return info.id;
  }
  return std::nullopt;
}

Scenario ParseScenario(const std::string& name) {
  const std::optional<Scenario> s = FindScenario(name);
  if (!s) {
    throw Error("unknown scenario '" + name + "' (expected one of " + JoinNames(ScenarioNames()) +
                ")");
  }
  return *s;
}

bool IsTestE(Scenario s) { return InfoOf(s).e_rotation_s > 0.0; }

const std::vector<Scenario>& PaperTests() {
  static const std::vector<Scenario> kTests = [] {
    std::vector<Scenario> tests;
    for (const ScenarioInfo& info : ScenarioTable()) {
      if (info.paper_test) tests.push_back(info.id);
    }
    return tests;
  }();
  return kTests;
}

const std::vector<std::string>& PaperTestNames() {
  static const std::vector<std::string> kNames = NamesOf(PaperTests());
  return kNames;
}

Scenario ParsePaperTest(const std::string& name) {
  const std::optional<Scenario> s = FindScenario(name);
  if (!s || !InfoOf(*s).paper_test) {
    throw Error("unknown paper test '" + name + "' (known: " + JoinNames(PaperTestNames()) + ")");
  }
  return *s;
}

}  // namespace mimu::sim
