// What `mimu evaluate ... --out-dir DIR` writes besides the report: results.json (schema in
// data/README.md), results.csv (one row per trial or test, method and seed) and results.md
// (the printed tables as Markdown). BROAD group figures are the mean of their trials' RMSEs,
// groups as BROAD's trials.json assigns them.
#ifndef MIMU_EVAL_RESULTS_H_
#define MIMU_EVAL_RESULTS_H_

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/broad_runner.h"
#include "eval/paper_tests.h"
#include "eval/reference_quality.h"
#include "eval/tables.h"

namespace mimu::eval {

/// Trial file stem -> the names of its groups, from `dir`/trials.json (the BROAD dataset's
/// index); an empty map when the file is absent. Throws mimu::Error naming the file when it
/// is not the expected {"trials": {STEM: {"groups": [NAME, ...]}}}.
std::map<std::string, std::vector<std::string>> ReadBroadGroups(const std::string& dir);

/// Everything one `mimu evaluate broad` run produced.
struct BroadResults {
  std::string dir;
  std::vector<BroadRunResult> runs;         ///< every method against the optical reference
  std::vector<BroadRunResult> vs_smoother;  ///< the filters against the smoother (or empty)
  std::vector<BroadRunResult> vs_aligned;   ///< the filters against the aligned optical (or empty)
  std::vector<ReferenceQualityRow> quality, quality_aligned;
  std::map<std::string, std::vector<std::string>> groups;  ///< ReadBroadGroups(dir)
};

/// {"kind": "broad", "dir", "trials": {TRIAL: {METHOD: {"total_rmse_deg", "heading_rmse_deg",
/// "inclination_rmse_deg", "runtime_s", "samples", ["aligned": {...}], ["vs_smoother": {...}],
/// ["vs_aligned_optical": {...}]}}}, "groups": {GROUP: {METHOD: {... means, "trials": n}}},
/// "mean": {METHOD: {...}}, ["reference_quality": [...]], ["reference_quality_aligned": [...]]}.
nlohmann::json ResultsJson(const BroadResults& r);
/// BROAD's groups (as ReadBroadGroups assigns them; in trials.json's order of first use): one
/// row per group with its trial count and each method's mean total RMSE (deg), as given. No
/// groups: a table with the header only.
TextTable BroadGroupTable(const BroadResults& r);
/// trial,method,reference,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,runtime_s
/// (reference: optical, aligned (per-estimate alignment), smoother, aligned_optical).
std::string ResultsCsv(const BroadResults& r);
std::string ResultsMarkdown(const BroadResults& r);

/// {"kind": "paper", "seeds", "tests": {TEST: {METHOD: PaperTestSummary::ToJson()}},
///  "results": [PaperTestResult::ToJson(), ...], ["reference_quality": [...]]}.
nlohmann::json ResultsJson(const PaperEvaluation& e);
/// test,method,seed,roll_rmse_deg,pitch_rmse_deg,yaw_rmse_deg,headline_deg,rating,
/// max_rmse_vs_smoother_deg,runtime_s
std::string ResultsCsv(const PaperEvaluation& e);
std::string ResultsMarkdown(const PaperEvaluation& e);

/// Writes results.json, results.csv, results.md and report.html (`html`, already rendered, so
/// that a failing plot leaves no file behind) into `dir` (created), each atomically.
void WriteResultFiles(const std::string& dir, const nlohmann::json& json, const std::string& csv,
                      const std::string& markdown, const std::string& html);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_RESULTS_H_
