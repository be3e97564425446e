// mimu smooth: the Ceres batch smoother over a whole log (smoother/smoother.h).
#include <iostream>
#include <string>

#include "apps/commands.h"
#include "core/error.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "smoother/smoother.h"

namespace mimu::apps {
namespace {

struct SmoothOptions {
  std::string input, calibration, params, out, summary, covariance;
  std::string gaps = "warn";  ///< --gaps: warn | refuse | split (apps/commands.h)
  bool strict = false;        ///< --strict: plausibility findings are errors
  int threads = 0;            ///< --threads: Ceres threads; 0 keeps solver.num_threads
};

void Run(const SmoothOptions& o) {
  ImuLog log = ReadImuChecked(o.input, o.strict);
  if (!o.calibration.empty()) {
    log = io::CalibrationFromJson(io::ReadJsonFile(o.calibration), o.calibration).Apply(log);
  }
  smoother::SmootherParams params =
      o.params.empty() ? smoother::SmootherParams()
                       : io::ParamsFromJson<smoother::SmootherParams>(
                             io::ReadJsonFile(o.params), o.params + ": smoother params");
  if (!o.covariance.empty()) params.compute_covariance = true;
  if (o.threads > 0) params.solver.num_threads = o.threads;
  // A calibration given fixes the magnetometer's: no self-calibration on top of it.
  if (!o.calibration.empty()) {
    params.magnetometer.self_calibration.mode = smoother::SelfCalibrationMode::kOff;
  }
  // Under --gaps split each stretch between gaps is smoothed as a log of its own and the
  // outputs joined; the summary then lists the stretches' summaries under "segments".
  const std::vector<LogSegment> segments = SegmentsForGaps(log, o.gaps, o.input, 2);
  std::vector<smoother::SmootherResult> results;
  for (size_t i = 0; i < segments.size(); ++i) {
    try {
      results.push_back(
          smoother::Smooth(SliceImuLog(log, segments[i].begin, segments[i].end), params));
    } catch (const Error& e) {
      // The log's file first: what went wrong belongs to that input.
      if (segments.size() == 1) throw Error(o.input + ": " + e.what());
      throw Error(o.input + ": --gaps split: stretch " + std::to_string(i + 1) + " of " +
                  std::to_string(segments.size()) + ": " + e.what());
    }
  }
  smoother::SmootherResult r = results[0];
  if (results.size() > 1) {
    std::vector<Trajectory> parts;
    for (const auto& x : results) parts.push_back(x.trajectory);
    r.trajectory = ConcatTrajectories(parts);
    for (size_t i = 1; i < results.size(); ++i) {
      VecX t(r.knot_t.size() + results[i].knot_t.size());
      t << r.knot_t, results[i].knot_t;
      r.knot_t = t;
      if (r.knot_covariance.empty() || results[i].knot_covariance.empty()) {
        r.knot_covariance.clear();
      } else {
        r.knot_covariance.insert(r.knot_covariance.end(), results[i].knot_covariance.begin(),
                                 results[i].knot_covariance.end());
      }
    }
  }
  // Every output is checked before the first is written, so a failure leaves none behind.
  // (Smooth() itself throws when Ceres finds no usable solution.)
  if (!o.covariance.empty() && r.knot_covariance.empty()) {
    throw Error(o.covariance +
                ": the orientation covariance could not be computed (the problem is "
                "rank-deficient or could not be evaluated); no output written");
  }
  io::WriteTrajectoryCsv(o.out, r.trajectory);
  io::Json summary = io::WriteParams(r.summary);
  if (results.size() > 1) {
    summary = io::Json::object();
    summary["segments"] = io::Json::array();
    for (size_t i = 0; i < results.size(); ++i) {
      io::Json s = io::WriteParams(results[i].summary);
      s["first_row"] = segments[i].begin + 2;  // CSV line numbers (the header is line 1)
      s["t_start"] = log.t[segments[i].begin];
      s["t_end"] = log.t[segments[i].end - 1];
      s["samples"] = segments[i].end - segments[i].begin;
      summary["segments"].push_back(std::move(s));
    }
  }
  summary["input"] = o.input;
  summary["samples"] = log.size();
  summary["params"] = io::WriteParams(params);
  if (!o.summary.empty()) io::WriteJsonFile(o.summary, summary);
  if (!o.covariance.empty()) {
    // One row per knot: t and the 3x3 earth-frame rotation-vector covariance (rad²), rows.
    io::CsvTable table;
    table.names = {"t"};
    const char* axes = "xyz";
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) table.names.push_back(std::string("cov_") + axes[a] + axes[b]);
    const int nk = static_cast<int>(r.knot_covariance.size());
    table.columns.assign(10, VecX(nk));
    for (int i = 0; i < nk; ++i) {
      table.columns[0][i] = r.knot_t[i];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) table.columns[1 + 3 * a + b][i] = r.knot_covariance[i](a, b);
    }
    io::WriteCsv(o.covariance, table);
  }
  if (results.size() > 1) {
    std::cout << "--gaps split: " << results.size() << " stretches smoothed apart; the figures "
              << "below are the first stretch's (all in the summary's \"segments\")\n";
  }
  std::cout << "smoothed " << log.size() << " samples (" << r.summary.num_knots << " knots) in "
            << r.summary.total_time_s << " s; magnetometer rejected "
            << 100.0 * r.summary.mag_rejected_fraction << " %; magnetometer latency "
            << (r.summary.mag_delay_estimated ? "estimated " : "") << 1e3 * r.summary.mag_delay_s
            << " ms\n";
  const smoother::SelfCalibrationReport& sc = r.summary.self_calibration;
  if (sc.decision == "applied") {
    const Vec3& b = sc.hard_iron;
    std::cout << "magnetometer self-calibration: the log looked uncalibrated (held-out magnitude "
              << "spread " << 100.0 * sc.spread_before << " % -> " << 100.0 * sc.spread_after
              << " %); applied the '" << sc.fit_type << "' fit, hard iron [" << b.x() << ", "
              << b.y() << ", " << b.z() << "]\n";
  } else if (sc.decision == "refused") {
    std::cout << "magnetometer self-calibration: the log looked uncalibrated, but " << sc.reason
              << "; readings used as given\n";
  }
  if (r.summary.hard_iron_estimated) {
    const Vec3& b = r.summary.hard_iron;
    std::cout << "joint hard iron [" << b.x() << ", " << b.y() << ", " << b.z()
              << "] (magnetometer units"
              << (r.summary.hard_iron_auto
                      ? "; switched on automatically: the readings' sphere is off-centre"
                      : "");
    const Vec3& b0 = r.summary.hard_iron_start;
    if (!b0.isZero()) {
      std::cout << "; sphere-fit start [" << b0.x() << ", " << b0.y() << ", " << b0.z() << "]";
    }
    std::cout << ")\n";
  }
  if (r.summary.soft_iron_estimated) {
    const Eigen::IOFormat rows(Eigen::StreamPrecision, Eigen::DontAlignCols, ", ", ", ", "[", "]",
                               "[", "]");
    std::cout << "joint soft iron A (readings corrected as A (m - b)) "
              << r.summary.soft_iron.format(rows) << "\n";
  }
  std::cout << r.summary.brief_report << "\n";
}

void Register(CLI::App& app) {
  auto opts = std::make_shared<SmoothOptions>();
  CLI::App* cmd = app.add_subcommand(
      "smooth", "Offline best-estimate orientation, gyro bias and magnetic disturbance");
  cmd->add_option("--input", opts->input, "IMU log (.csv or BROAD .mat)")->required();
  cmd->add_option("--calibration", opts->calibration, "calibration JSON applied first");
  cmd->add_option("--params", opts->params,
                  "smoother parameters JSON (keys: `mimu params smoother`)");
  cmd->add_option("--out", opts->out, "output trajectory CSV")->required();
  cmd->add_option("--summary", opts->summary, "output summary JSON");
  cmd->add_option("--covariance", opts->covariance,
                  "output per-knot 3x3 orientation covariance CSV (rad², earth frame)");
  cmd->add_option("--threads", opts->threads,
                  "Ceres threads, overriding solver.num_threads (1: the result does not depend "
                  "on thread scheduling; mimu batch uses 1)")
      ->check(CLI::PositiveNumber);
  AddGapsOption(cmd, &opts->gaps);
  AddStrictFlag(cmd, &opts->strict);
  cmd->callback([opts]() { Run(*opts); });
}

const CommandRegistrar kRegistrar("smooth", &Register);

}  // namespace
}  // namespace mimu::apps
