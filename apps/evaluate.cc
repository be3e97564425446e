// `mimu evaluate`: compare methods (the smoother and the online filters) on
//   broad  the BROAD recordings (per-trial and mean total / heading / inclination RMSE), and
//   paper  the simulated standardized tests A–E of Fan, Li, Liu 2018 (Table 5 ratings and the
//          mean ± SD figures behind them, Tables 3–4).
// Method dispatch, runners and tables are in eval/ (estimators.h, broad_runner.h,
// paper_tests.h, tables.h).
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/parallel.h"
#include "eval/broad_runner.h"
#include "eval/data_paths.h"
#include "eval/estimators.h"
#include "eval/evaluation_report.h"
#include "eval/paper_tests.h"
#include "eval/reference_quality.h"
#include "eval/report.h"
#include "eval/results.h"
#include "eval/tables.h"

namespace mimu::apps {
namespace {

/// Options shared by both subcommands: the methods and their params files.
struct MethodOptions {
  std::vector<std::string> methods;
  std::map<std::string, std::string> params_files;  // method -> JSON path ("" = defaults)
  std::string json_out;
  std::string out_dir;     // results.json/csv/md and report.html ("" = none)
  std::string jobs = "1";  // parsed here so a bad value is a one-line mimu::Error
  bool quiet = false;
};

struct BroadCliOptions {
  MethodOptions m;
  std::string dir;
  std::string trials;  // substring filter on trial names
  bool aligned = false;
  std::string reference = "optical";  // optical | smoother | both
  std::string align_world = "imu";    // imu | smoother: the optical world's rotation from
};

struct PaperCliOptions {
  MethodOptions m;
  std::vector<std::string> tests;
  std::string seeds = "3";  // parsed here so a bad value is a one-line mimu::Error
};

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

/// An integer >= 1 given as `option`'s value.
int ParsePositive(const std::string& option, const std::string& text) {
  size_t used = 0;
  int n = 0;
  try {
    n = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || n < 1) {
    throw Error(option + " must be an integer >= 1, got '" + text + "'");
  }
  return n;
}

int ParseSeedCount(const std::string& text) { return ParsePositive("--seeds", text); }
int ParseJobs(const std::string& text) { return ParsePositive("--jobs", text); }

/// Checks the method list and reads the params files; throws mimu::Error on a bad name, a
/// params file for an unselected method, or an unreadable/invalid file.
std::map<std::string, nlohmann::json> ResolveMethods(const MethodOptions& o) {
  if (o.methods.empty()) throw Error("--methods: no method given");
  const auto& known = eval::EstimatorMethods();
  for (const auto& m : o.methods) {
    if (std::find(known.begin(), known.end(), m) == known.end()) {
      throw Error("--methods: unknown method '" + m + "' (known: " + Join(known) + ")");
    }
    if (std::count(o.methods.begin(), o.methods.end(), m) > 1) {
      throw Error("--methods: '" + m + "' given twice");
    }
  }
  std::map<std::string, nlohmann::json> params;
  for (const auto& [method, path] : o.params_files) {
    if (path.empty()) continue;
    if (std::find(o.methods.begin(), o.methods.end(), method) == o.methods.end()) {
      throw Error("--params-" + method + " given but '" + method + "' is not in --methods (" +
                  Join(o.methods) + ")");
    }
    nlohmann::json j = io::ReadJsonFile(path);
    if (!j.is_object()) throw Error(path + ": method params must be a JSON object");
    // Check the keys now, naming the file, before any data is processed.
    try {
      eval::MakeEstimator(method, j);
    } catch (const Error& e) {
      throw Error(path + ": " + e.what());
    }
    params[method] = std::move(j);
  }
  return params;
}

void AddMethodOptions(CLI::App* cmd, MethodOptions* o) {
  o->methods = eval::NineAxisEstimatorMethods();
  cmd->add_option("--methods", o->methods,
                  "comma-separated methods (default: " + Join(eval::NineAxisEstimatorMethods()) +
                      "; known: " + Join(eval::EstimatorMethods()) + ")")
      ->delimiter(',');
  for (const auto& m : eval::EstimatorMethods()) {
    cmd->add_option("--params-" + m, o->params_files[m],
                    "params JSON for " + m + " (keys: mimu params " + m + ")");
  }
  cmd->add_option("--json", o->json_out, "also write every figure to this JSON file");
  cmd->add_option("--out-dir", o->out_dir,
                  "write results.json, results.csv, results.md and report.html (plots) here");
  cmd->add_option("-j,--jobs", o->jobs,
                  "run trials / (test, seed) pairs on N threads (default 1; numbers do not "
                  "depend on N)");
  cmd->add_flag("--quiet", o->quiet, "no progress lines on stderr");
}

void RunBroadCommand(const BroadCliOptions& o) {
  const std::map<std::string, nlohmann::json> params = ResolveMethods(o.m);
  const int jobs = ParseJobs(o.m.jobs);
  const std::string dir = o.dir.empty() ? eval::DefaultBroadDir() : o.dir;
  std::vector<io::BroadTrial> trials;
  for (const std::string& path : eval::ListBroadTrials(dir)) {
    if (!o.trials.empty() &&
        std::filesystem::path(path).filename().string().find(o.trials) == std::string::npos)
      continue;
    trials.push_back(io::ReadBroadMat(path));
  }
  if (trials.empty()) throw Error(dir + ": no BROAD trial matches --trials '" + o.trials + "'");
  eval::BroadResults results;
  results.dir = dir;
  results.groups = eval::ReadBroadGroups(dir);
  auto estimator = [&params](const std::string& method) {
    auto it = params.find(method);
    return eval::MakeEstimator(method, it == params.end() ? nlohmann::json::object() : it->second);
  };
  auto progress = [&o](const std::string& what) {
    return [&o, what](const std::string& line) {
      if (!o.m.quiet) std::cerr << "mimu evaluate broad: " << what << line << "\n";
    };
  };
  // Reference quality needs the smoother's estimate of each trial as a second reference: kept
  // from the smoother's own run when it is among the methods, else smoothed once here.
  const bool quality = o.reference != "optical";
  const bool report = !o.m.out_dir.empty();
  std::mutex mutex;
  std::map<std::string, Trajectory> smoothed;  // trial -> the smoother's estimate
  // Each filter's error blocks against the optical reference, as given and aligned (trial ->
  // method -> blocks), for the pair determinacy of the reference-quality rows.
  using BlockMap = std::map<std::string, std::map<std::string, eval::ErrorBlocks>>;
  BlockMap blocks_given, blocks_aligned;
  // A trial whose movement phase has fewer scored samples than blocks gets none: its row's
  // pair columns read "-" (the scores themselves are not affected).
  auto keep_blocks = [&mutex](BlockMap& into, const io::BroadTrial& t, const std::string& method,
                              const Trajectory& e) {
    std::optional<eval::ErrorBlocks> b = eval::TotalErrorBlocks(
        e, t.reference, eval::MovementMask(t.reference, t.name), eval::kPairBlocks);
    if (!b) return;
    std::lock_guard<std::mutex> lock(mutex);
    into[t.name][method] = std::move(*b);
  };
  eval::BroadReportSeries series;
  for (const auto& method : o.m.methods) {
    const eval::LogEstimator est = estimator(method);
    const bool keep = quality && method == "smoother";
    const bool pair_blocks = quality && method != "smoother";
    eval::BroadRunOptions ro;
    ro.aligned = o.aligned;
    ro.jobs = jobs;
    ro.progress = progress("");
    results.runs.push_back(eval::RunBroadTrials(
        trials, method,
        [&](const io::BroadTrial& t) {
          Trajectory e = est(t.imu);
          if (pair_blocks) keep_blocks(blocks_given, t, method, e);
          std::lock_guard<std::mutex> lock(mutex);
          if (keep) smoothed[t.name] = e;
          if (report) series.Add(t, method, e);
          return e;
        },
        ro));
  }
  // The filters once more, scored against the smoother (a filter pass costs milliseconds).
  std::vector<eval::BroadRunResult> optical_filters;
  if (quality) {
    if (smoothed.empty()) {
      const eval::LogEstimator smooth = estimator("smoother");
      eval::BroadRunOptions ro;
      ro.jobs = jobs;
      ro.progress = progress("reference ");
      eval::RunBroadTrials(
          trials, "smoother",
          [&](const io::BroadTrial& t) {
            Trajectory e = smooth(t.imu);
            std::lock_guard<std::mutex> lock(mutex);
            smoothed[t.name] = e;
            return e;
          },
          ro);
    }
    std::vector<io::BroadTrial> against_smoother;
    for (const io::BroadTrial& t : trials) {
      against_smoother.push_back(eval::WithSmootherReference(t, smoothed.at(t.name)));
    }
    // Aligned: the optical reference carried into the IMU's earth frame once per trial by the
    // toolkit's mocap alignment, and the filters scored against it as given.
    std::vector<io::BroadTrial> aligned_trials;
    if (o.aligned) {
      aligned_trials.resize(trials.size());
      ParallelFor(static_cast<int>(trials.size()), jobs, [&](int i) {
        aligned_trials[i] = eval::WithAlignedOpticalReference(
            trials[i], nullptr,
            o.align_world == "smoother" ? &smoothed.at(trials[i].name) : nullptr);
      });
    }
    for (size_t m = 0; m < o.m.methods.size(); ++m) {
      if (o.m.methods[m] == "smoother") continue;
      const eval::LogEstimator est = estimator(o.m.methods[m]);
      optical_filters.push_back(results.runs[m]);
      eval::BroadRunOptions ro;
      ro.jobs = jobs;
      auto run = [&est](const io::BroadTrial& t) { return est(t.imu); };
      results.vs_smoother.push_back(
          eval::RunBroadTrials(against_smoother, o.m.methods[m], run, ro));
      if (o.aligned) {
        const std::string& method = o.m.methods[m];
        auto run_aligned = [&](const io::BroadTrial& t) {
          Trajectory e = est(t.imu);
          keep_blocks(blocks_aligned, t, method, e);
          return e;
        };
        results.vs_aligned.push_back(eval::RunBroadTrials(aligned_trials, method, run_aligned, ro));
      }
    }
    if (optical_filters.size() < 2) {
      throw Error("--reference " + o.reference + ": needs at least two filters in --methods");
    }
    results.quality = eval::CompareReferences(optical_filters, results.vs_smoother, false);
    eval::AddPairDeterminacy(results.quality, blocks_given);
    if (o.aligned) {
      results.quality_aligned =
          eval::CompareReferences(results.vs_aligned, results.vs_smoother, false);
      eval::AddPairDeterminacy(results.quality_aligned, blocks_aligned);
    }
  }
  const std::vector<eval::BroadRunResult>& runs = results.runs;
  std::cout << "BROAD: " << trials.size() << " trial(s) in " << dir
            << "; RMSE in deg over movement == 1, estimates scored as given (no time shift, no "
               "heading offset removed)\n"
            << "Data: Laidig, Caruso, Cereatti, Seel, BROAD, Data 6(7):72, 2021, CC BY 4.0\n\n";
  if (o.reference != "smoother") std::cout << eval::FormatBroadComparison(runs) << "\n";
  if (quality) {
    std::cout << "Filters scored against the smoother's estimate (movement phase, as given):\n\n"
              << eval::FormatBroadComparison(results.vs_smoother) << "\n"
              << "Reference quality: per trial, Spearman's rho of the filters' total RMSE "
                 "against the optical reference (as given) and against the smoother, and the "
                 "mean absolute difference of the two RMSEs (total; |d| heading and incl.: "
                 "the same for the heading and inclination RMSEs). "
              << eval::PairDeterminacyDescription() << "\n\n"
              << eval::FormatReferenceQuality(results.quality) << "\n";
    if (o.aligned) {
      std::cout << "The same with the optical reference aligned into the IMU's earth frame by "
                   "the toolkit's mocap alignment (cluster-to-IMU rotation and lag from the gyro, "
                << (o.align_world == "imu"
                        ? "world tilt from the accelerometer, heading from the magnetometer"
                        : "world from the smoother's estimate")
                << "; one alignment per trial, the filters scored as given):\n\n"
                << eval::FormatReferenceQuality(results.quality_aligned) << "\n";
    }
  }
  if (o.aligned) {
    std::cout << "Aligned (the IMU's lag behind the reference from the gyro, then the constant "
                 "earth- and sensor-frame rotations that best fit each estimate, removed; not "
                 "comparable with published BROAD figures):\n\n"
              << eval::FormatBroadComparison(runs, true) << "\n";
  }
  eval::TextTable rt({"method", "mean runtime [s]", "total runtime [s]"});
  for (const auto& run : runs) {
    rt.AddRow({run.method, eval::FormatNumber(run.mean_runtime_s, 3),
               eval::FormatNumber(run.total_runtime_s, 3)});
  }
  std::cout << rt.Format();
  if (report) {
    const std::string page = (std::filesystem::path(o.m.out_dir) / "report.html").string();
    const std::string html =
        eval::report::ReportHtml("mimukit: BROAD evaluation",
                                 std::to_string(trials.size()) + " trial(s) in " + dir +
                                     "; data: Laidig, Caruso, Cereatti, Seel, BROAD, Data 6(7):72, "
                                     "2021, CC BY 4.0",
                                 series.Sections(results));
    eval::WriteResultFiles(o.m.out_dir, eval::ResultsJson(results), eval::ResultsCsv(results),
                           eval::ResultsMarkdown(results), html);
    std::cout << "wrote " << o.m.out_dir << "/results.json, results.csv, results.md\n"
              << "report: " << page << "\n";
  }
  if (!o.m.json_out.empty()) {
    nlohmann::json j = {{"dir", dir}, {"runs", nlohmann::json::array()}};
    for (const auto& run : runs) {
      nlohmann::json r = eval::ToJson(run);
      auto it = params.find(run.method);
      r["params"] = it == params.end() ? nlohmann::json::object() : it->second;
      j["runs"].push_back(std::move(r));
    }
    if (quality) {
      j["reference_quality"] = eval::ToJson(results.quality);
      if (o.aligned) j["reference_quality_aligned"] = eval::ToJson(results.quality_aligned);
    }
    io::WriteJsonFile(o.m.json_out, j);
    std::cout << "wrote " << o.m.json_out << "\n";
  }
}

void RunPaperCommand(const PaperCliOptions& o) {
  eval::PaperEvaluationSpec spec;
  spec.params = ResolveMethods(o.m);
  spec.methods = o.m.methods;
  if (o.tests.empty()) throw Error("--tests: no test given");
  const auto& known = eval::PaperTestNames();
  for (const auto& t : o.tests) {
    if (std::find(known.begin(), known.end(), t) == known.end()) {
      throw Error("--tests: unknown test '" + t + "' (known: " + Join(known) + ")");
    }
  }
  spec.tests = o.tests;
  const int seeds = ParseSeedCount(o.seeds);
  spec.seeds.clear();
  for (int s = 1; s <= seeds; ++s) spec.seeds.push_back(static_cast<uint64_t>(s));
  spec.jobs = ParseJobs(o.m.jobs);
  if (!o.m.quiet) {
    spec.progress = [](const std::string& msg) {
      std::cerr << "mimu evaluate paper: " << msg << "\n";
    };
  }
  eval::PaperReportSeries series;
  if (!o.m.out_dir.empty()) {
    spec.on_estimate = [&series](const sim::SimOutput& sim, const std::string& method,
                                 const Trajectory& estimate) { series.Add(sim, method, estimate); };
  }
  const eval::PaperEvaluation e = eval::EvaluatePaperTests(spec);
  std::cout << "Standardized tests of Fan, Li, Liu 2018 (Sensors 18:76) on the simulator, seeds 1-"
            << seeds << "; every log calibrated with the simulator's true calibration.\n"
            << "Protocol for the filters: B magnetic rejection off, E threshold rejection 0.05 "
               "a.u., A/C/D defaults (Table 1); the smoother runs with its own params.\n"
            << "Rating (Table 5): " << eval::RatingRuleText()
            << "; on the seed mean of the figure in the last column.\n\n"
            << eval::FormatPaperRatings(e) << "\n"
            << "Figures behind the ratings, mean ± SD over seeds (deg; deviations from the value "
               "at the disturbance onset, RMSEs against the truth):\n\n"
            << eval::FormatPaperFigures(e);
  const std::vector<eval::ReferenceQualityRow> quality = eval::PaperReferenceQuality(e);
  if (!quality.empty()) {
    std::cout << "\nReference quality: per test, Spearman's rho of the filters' max roll/pitch/yaw "
                 "RMSE (seed means) against the truth and against the smoother's estimate of the "
                 "same logs, and the mean absolute difference:\n\n"
              << eval::FormatReferenceQuality(quality, "truth");
  }
  if (!o.m.out_dir.empty()) {
    const std::string page = (std::filesystem::path(o.m.out_dir) / "report.html").string();
    const std::string html =
        eval::report::ReportHtml("mimukit: standardized tests A-E (Fan, Li, Liu 2018)",
                                 "simulated, seeds 1-" + std::to_string(seeds) +
                                     "; every log calibrated with the simulator's true calibration",
                                 series.Sections(e));
    eval::WriteResultFiles(o.m.out_dir, eval::ResultsJson(e), eval::ResultsCsv(e),
                           eval::ResultsMarkdown(e), html);
    std::cout << "wrote " << o.m.out_dir << "/results.json, results.csv, results.md\n"
              << "report: " << page << "\n";
  }
  if (!o.m.json_out.empty()) {
    io::WriteJsonFile(o.m.json_out, e.ToJson());
    std::cout << "wrote " << o.m.json_out << "\n";
  }
}

void Register(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "evaluate", "Compare the smoother and the filters on BROAD or the paper's tests A-E");
  cmd->require_subcommand(1);

  auto broad = std::make_shared<BroadCliOptions>();
  CLI::App* b = cmd->add_subcommand(
      "broad", "Per-trial and mean BROAD RMSE (total/heading/inclination) per method");
  b->add_option("--dir,--data", broad->dir,
                "directory of BROAD .mat trials (default $MIMU_BROAD_DIR, else "
                "../shared/broad beside the checkout)");
  b->add_option("--trials", broad->trials, "only trials whose file name contains this");
  b->add_flag("--aligned", broad->aligned,
              "also score aligned: the reference's lag (from the gyro) and the constant earth- and "
              "sensor-frame rotations removed (eval/aligned_scoring.h), beside the as-given table");
  b->add_option("--reference", broad->reference,
                "what the filters are scored against: the optical reference, the smoother's "
                "estimate, or both, with the rank agreement of the two (reference quality)")
      ->check(CLI::IsMember({"optical", "smoother", "both"}))
      ->capture_default_str();
  b->add_option("--align-world", broad->align_world,
                "with --reference smoother|both and --aligned: the optical world's rotation to "
                "the earth from the IMU (accelerometer tilt, magnetometer heading) or from the "
                "smoother's estimate (the mocap alignment's from-trajectory world)")
      ->check(CLI::IsMember({"imu", "smoother"}))
      ->capture_default_str();
  AddMethodOptions(b, &broad->m);
  b->callback([broad] { RunBroadCommand(*broad); });

  auto paper = std::make_shared<PaperCliOptions>();
  paper->tests = eval::PaperTestNames();
  CLI::App* p = cmd->add_subcommand(
      "paper", "Simulated tests A-E of Fan et al. 2018: Table 5 ratings and mean ± SD figures");
  p->add_option("--tests", paper->tests,
                "comma-separated tests (default: " + Join(eval::PaperTestNames()) + ")")
      ->delimiter(',');
  p->add_option("--seeds", paper->seeds, "run seeds 1..N (default 3)");
  AddMethodOptions(p, &paper->m);
  p->callback([paper] { RunPaperCommand(*paper); });
}

const CommandRegistrar kRegistrar("evaluate", &Register);

}  // namespace
}  // namespace mimu::apps
