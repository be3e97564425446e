#include "eval/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "eval/tables.h"

namespace mimu::eval {
namespace {

std::string Csv(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", v);
  return buf;
}

void AddCsvRows(std::ostringstream* os, const std::vector<BroadRunResult>& runs,
                const std::string& reference, bool aligned) {
  for (const BroadRunResult& run : runs) {
    for (const BroadTrialResult& t : run.trials) {
      if (aligned && !t.aligned) continue;
      const RmseSet& s = aligned ? t.aligned->all : t.metrics.all;
      *os << t.name << ',' << run.method << ',' << reference << ',' << Csv(s.total_deg) << ','
          << Csv(s.heading_deg) << ',' << Csv(s.inclination_deg) << ',' << Csv(t.runtime_s) << '\n';
    }
  }
}

/// The trial entries of runs against one reference, under `key` in trials[TRIAL][METHOD].
void AddTrialEntries(nlohmann::json* trials, const std::vector<BroadRunResult>& runs,
                     const std::string& key) {
  for (const BroadRunResult& run : runs) {
    for (const BroadTrialResult& t : run.trials) {
      nlohmann::json& m = (*trials)[t.name][run.method];
      if (key.empty()) {
        m = t.metrics.ToJson();
        m["runtime_s"] = t.runtime_s;
        m["imu_samples"] = t.samples;
        if (t.aligned) m["aligned"] = t.aligned->ToJson();
      } else {
        m[key] = t.metrics.ToJson();
      }
    }
  }
}

/// A BROAD group's member trials' metrics per method.
struct GroupMembers {
  std::string group;
  std::map<std::string, std::vector<OrientationMetrics>> by_method;
};

/// The groups of the runs' trials, in the order the trials name them (all_trials, undisturbed,
/// rotation, ...), each with its members' metrics per method.
std::vector<GroupMembers> MembersOfGroups(const BroadResults& r) {
  std::vector<GroupMembers> out;
  for (const BroadRunResult& run : r.runs) {
    for (const BroadTrialResult& t : run.trials) {
      auto it = r.groups.find(t.name);
      if (it == r.groups.end()) continue;
      for (const std::string& g : it->second) {
        auto m = std::find_if(out.begin(), out.end(),
                              [&g](const GroupMembers& x) { return x.group == g; });
        if (m == out.end()) m = out.insert(out.end(), GroupMembers{g, {}});
        m->by_method[run.method].push_back(t.metrics);
      }
    }
  }
  return out;
}

}  // namespace

std::map<std::string, std::vector<std::string>> ReadBroadGroups(const std::string& dir) {
  std::map<std::string, std::vector<std::string>> out;
  const std::string path = (std::filesystem::path(dir) / "trials.json").string();
  if (!std::filesystem::exists(path)) return out;
  const nlohmann::json j = io::ReadJsonFile(path);
  if (!j.is_object() || !j.contains("trials") || !j["trials"].is_object()) {
    throw Error(path + ": expected an object with a \"trials\" object");
  }
  for (const auto& [stem, trial] : j["trials"].items()) {
    if (!trial.is_object() || !trial.contains("groups") || !trial["groups"].is_array()) {
      throw Error(path + ": trial '" + stem + "' has no \"groups\" array");
    }
    for (const auto& g : trial["groups"]) {
      if (!g.is_string()) throw Error(path + ": trial '" + stem + "': a group is not a string");
      out[stem].push_back(g.get<std::string>());
    }
  }
  return out;
}

nlohmann::json ResultsJson(const BroadResults& r) {
  nlohmann::json j = {{"kind", "broad"}, {"dir", r.dir}};
  nlohmann::json trials = nlohmann::json::object();
  AddTrialEntries(&trials, r.runs, "");
  AddTrialEntries(&trials, r.vs_smoother, "vs_smoother");
  AddTrialEntries(&trials, r.vs_aligned, "vs_aligned_optical");
  j["trials"] = trials;
  nlohmann::json mean = nlohmann::json::object();
  for (const BroadRunResult& run : r.runs) {
    mean[run.method] = run.mean.ToJson();
    mean[run.method]["runtime_s"] = run.mean_runtime_s;
    if (run.aligned_mean) mean[run.method]["aligned"] = run.aligned_mean->ToJson();
  }
  j["mean"] = mean;
  // Groups: the mean of the member trials present in this run.
  nlohmann::json groups = nlohmann::json::object();
  for (const GroupMembers& g : MembersOfGroups(r)) {
    for (const auto& [method, metrics] : g.by_method) {
      nlohmann::json m = MeanOfTrials(metrics).ToJson();
      m["trials"] = metrics.size();
      groups[g.group][method] = m;
    }
  }
  j["groups"] = groups;
  if (!r.quality.empty()) j["reference_quality"] = ToJson(r.quality);
  if (!r.quality_aligned.empty()) j["reference_quality_aligned"] = ToJson(r.quality_aligned);
  return j;
}

TextTable BroadGroupTable(const BroadResults& r) {
  std::vector<std::string> head = {"group", "trials"};
  for (const BroadRunResult& run : r.runs) head.push_back(run.method + " total");
  TextTable t(head);
  for (const GroupMembers& g : MembersOfGroups(r)) {
    std::vector<std::string> row = {g.group, std::to_string(g.by_method.begin()->second.size())};
    for (const BroadRunResult& run : r.runs) {
      row.push_back(FormatNumber(MeanOfTrials(g.by_method.at(run.method)).all.total_deg, 2));
    }
    t.AddRow(row);
  }
  return t;
}

std::string ResultsCsv(const BroadResults& r) {
  std::ostringstream os;
  os << "trial,method,reference,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,runtime_s\n";
  AddCsvRows(&os, r.runs, "optical", false);
  AddCsvRows(&os, r.runs, "aligned", true);
  AddCsvRows(&os, r.vs_smoother, "smoother", false);
  AddCsvRows(&os, r.vs_aligned, "aligned_optical", false);
  return os.str();
}

std::string ResultsMarkdown(const BroadResults& r) {
  std::ostringstream os;
  os << "# BROAD evaluation\n\n"
     << r.runs.at(0).trials.size() << " trial(s) in `" << r.dir
     << "`; RMSE in degrees over the movement phase, estimates as given.\n"
     << "Data: Laidig, Caruso, Cereatti, Seel, BROAD, Data 6(7):72, 2021, CC BY 4.0.\n\n"
     << "## Against the optical reference\n\n"
     << BroadComparisonTable(r.runs).FormatMarkdown() << "\n";
  if (!r.groups.empty()) {
    os << "## BROAD groups (mean total RMSE over the group's trials present)\n\n"
       << BroadGroupTable(r).FormatMarkdown() << "\n";
  }
  if (r.runs[0].aligned_mean) {
    os << "## Aligned (lag and constant rotations removed per estimate)\n\n"
       << BroadComparisonTable(r.runs, true).FormatMarkdown() << "\n";
  }
  if (!r.vs_smoother.empty()) {
    os << "## Filters against the smoother's estimate\n\n"
       << BroadComparisonTable(r.vs_smoother).FormatMarkdown() << "\n";
  }
  if (!r.quality.empty()) {
    os << "## Reference quality (optical as given)\n\n"
       << ReferenceQualityTable(r.quality).FormatMarkdown() << "\n";
  }
  if (!r.quality_aligned.empty()) {
    os << "## Reference quality (optical aligned by the mocap alignment)\n\n"
       << ReferenceQualityTable(r.quality_aligned).FormatMarkdown() << "\n";
  }
  return os.str();
}

nlohmann::json ResultsJson(const PaperEvaluation& e) {
  nlohmann::json j = {{"kind", "paper"}};
  nlohmann::json tests = nlohmann::json::object();
  for (const PaperTestSummary& s : e.summaries) tests[s.test][s.method] = s.ToJson();
  j["tests"] = tests;
  nlohmann::json results = nlohmann::json::array();
  for (const PaperTestResult& r : e.results) results.push_back(r.ToJson());
  j["results"] = results;
  if (!e.summaries.empty()) j["seeds"] = e.summaries[0].seeds;
  const std::vector<ReferenceQualityRow> q = PaperReferenceQuality(e);
  if (!q.empty()) j["reference_quality"] = ToJson(q);
  return j;
}

std::string ResultsCsv(const PaperEvaluation& e) {
  std::ostringstream os;
  os << "test,method,seed,roll_rmse_deg,pitch_rmse_deg,yaw_rmse_deg,headline_deg,rating,"
        "max_rmse_vs_smoother_deg,runtime_s\n";
  for (const PaperTestResult& r : e.results) {
    const RmseSet& a = r.accuracy.all;
    const RmseSet& s = r.accuracy_vs_smoother.all;
    const double vs = r.scored_vs_smoother ? s.max_rpy_deg() : NAN;
    os << r.test << ',' << r.method << ',' << r.seed << ',' << Csv(a.roll_deg) << ','
       << Csv(a.pitch_deg) << ',' << Csv(a.yaw_deg) << ',' << Csv(r.headline_deg) << ','
       << RatingName(r.rating) << ',' << Csv(vs) << ',' << Csv(r.runtime_s) << '\n';
  }
  return os.str();
}

std::string ResultsMarkdown(const PaperEvaluation& e) {
  std::ostringstream os;
  os << "# Standardized tests of Fan, Li, Liu 2018 (Sensors 18:76) on the simulator\n\n"
     << "## Ratings (Table 5: " << RatingRuleText() << ")\n\n"
     << PaperRatingsTable(e).FormatMarkdown() << "\n## Figures (mean ± SD over seeds, deg)\n\n";
  for (const TextTable& t : PaperFiguresTables(e)) os << t.FormatMarkdown() << "\n";
  const std::vector<ReferenceQualityRow> q = PaperReferenceQuality(e);
  if (!q.empty()) {
    os << "## Reference quality: the filters' max RMSE against the truth and against the "
          "smoother\n\n"
       << ReferenceQualityTable(q, "truth").FormatMarkdown() << "\n";
  }
  return os.str();
}

void WriteResultFiles(const std::string& dir, const nlohmann::json& json, const std::string& csv,
                      const std::string& markdown, const std::string& html) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create the output directory: " + ec.message());
  const std::filesystem::path d(dir);
  io::WriteJsonFile((d / "results.json").string(), json);
  io::WriteFileAtomic((d / "results.csv").string(), csv);
  io::WriteFileAtomic((d / "results.md").string(), markdown);
  io::WriteFileAtomic((d / "report.html").string(), html);
}

}  // namespace mimu::eval
