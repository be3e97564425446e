// Scenario identities: the standardized tests A–E of Fan, Li, Liu 2018 (Sensors 18:76,
// Section 3) plus the hand calibration routine and the mocap alignment procedure, as one enum
// with one table of their properties. Names ("A", "E30", "calibration", ...) are for the edge
// (command lines, files, tables); code inside the library passes the enum.
#ifndef MIMU_SIM_SCENARIO_ID_H_
#define MIMU_SIM_SCENARIO_ID_H_

#include <optional>
#include <string>
#include <vector>

namespace mimu::sim {

enum class Scenario { kA, kB, kC, kD, kE10, kE30, kE60, kCalibration, kAlignment };

/// One row of the scenario table.
struct ScenarioInfo {
  Scenario id;
  const char* name;  ///< as on the command line and in truth.json, e.g. "E30"
  bool paper_test;   ///< one of the paper's tests A–E (rated in Table 5)
  /// Test E: duration of the rotation in the disturbed region P2, s (Section 3.5); 0 for the
  /// others.
  double e_rotation_s;
  /// Simulates mocap markers by default (A and alignment), else orientation only.
  bool default_markers;
};

/// Every scenario, in the paper's order (A, B, C, D, E10, E30, E60), then calibration and
/// alignment.
const std::vector<ScenarioInfo>& ScenarioTable();
const ScenarioInfo& InfoOf(Scenario s);
/// The scenario's name, e.g. "E10".
const char* ScenarioName(Scenario s);
/// The names of ScenarioTable(), in its order.
const std::vector<std::string>& ScenarioNames();
/// nullopt for an unknown name (names are case-sensitive).
std::optional<Scenario> FindScenario(const std::string& name);
/// Throws mimu::Error "unknown scenario 'X' (expected one of A, B, ...)".
Scenario ParseScenario(const std::string& name);

/// True for E10, E30, E60.
bool IsTestE(Scenario s);
/// The paper's tests A–E, in its order.
const std::vector<Scenario>& PaperTests();
/// Their names: A, B, C, D, E10, E30, E60.
const std::vector<std::string>& PaperTestNames();
/// Throws mimu::Error "unknown paper test 'X' (known: A, B, ...)" for a name that is not a
/// paper test (calibration and alignment included).
Scenario ParsePaperTest(const std::string& name);

}  // namespace mimu::sim

#endif  // MIMU_SIM_SCENARIO_ID_H_
