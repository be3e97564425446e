// Reference quality (issue 16's first slice): does scoring the online filters against the
// smoother's output rank them as scoring against the optical reference does? Per BROAD trial,
// each filter's total RMSE against the optical reference (as given, or aligned) and against
// the smoother's estimate over the same movement samples; Spearman's rank correlation of the
// two lists and the mean absolute difference of the RMSEs.
#ifndef MIMU_EVAL_REFERENCE_QUALITY_H_
#define MIMU_EVAL_REFERENCE_QUALITY_H_

#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/alignment.h"
#include "core/io/broad_mat.h"
#include "core/types.h"
#include "eval/broad_runner.h"
#include "eval/paper_tests.h"
#include "eval/tables.h"

namespace mimu::eval {

/// Spearman's ρ of two equally long lists: Pearson's correlation of their ranks, ties given
/// their mean rank. NaN for fewer than two values or when a list is constant. Throws
/// mimu::Error when the sizes differ.
double SpearmanRho(const std::vector<double>& a, const std::vector<double>& b);

/// `trial` with its reference replaced by `smoothed` (the movement mask kept), so that
/// ScoreBroadTrial scores an estimate against the smoother over the same samples. Throws
/// mimu::Error when `smoothed` is not on the trial's IMU timestamps.
io::BroadTrial WithSmootherReference(const io::BroadTrial& trial, const Trajectory& smoothed);

/// `trial` with its optical reference carried into the IMU's earth frame by the toolkit's own
/// mocap alignment (calib::AlignMocap, the optical orientation taken as the marker cluster's):
/// the cluster-to-IMU rotation and the time offset from the gyro, and the optical world's
/// rotation to the earth either from the IMU (`world` null: tilt from the accelerometer,
/// heading from the magnetometer's clean samples) or from a trajectory on the IMU timestamps
/// (`world`, e.g. the smoother's estimate: the chordal mean rotation between the two). One
/// constant rotation per frame and one lag per trial, whatever the estimate scored; the
/// movement mask kept. `alignment` (optional) receives the fit. Throws mimu::Error naming the
/// trial when the alignment refuses.
io::BroadTrial WithAlignedOpticalReference(const io::BroadTrial& trial,
                                           calib::AlignmentResult* alignment = nullptr,
                                           const Trajectory* world = nullptr);

struct ReferenceQualityRow {
  std::string trial;                  ///< BROAD trial, or paper test
  std::vector<std::string> methods;   ///< the filters, in the order of the RMSEs
  std::vector<double> rmse_optical;   ///< total RMSE against the optical reference (or the
                                      ///< simulator's truth), deg
  std::vector<double> rmse_smoother;  ///< total RMSE against the smoother's estimate, deg
  double spearman_rho = 0.0;          ///< of the two lists
  double mean_abs_diff_deg = 0.0;     ///< mean |rmse_optical − rmse_smoother|
  /// BROAD rows: the same mean for the heading and the inclination RMSE (BROAD's metrics), deg:
  /// where the two references disagree. NaN for the paper's tests (scored on roll/pitch/yaw).
  double mean_abs_diff_heading_deg = std::numeric_limits<double>::quiet_NaN();
  double mean_abs_diff_inclination_deg = std::numeric_limits<double>::quiet_NaN();
  /// Pair determinacy (AddPairDeterminacy; −1 when not computed). Of the n(n−1)/2 pairs of
  /// methods: those the two references order differently (`pairs_discordant`), those whose
  /// difference of total RMSE against the optical reference exceeds kOrderedPairSe jackknife
  /// standard errors, i.e. whose order the trial itself determines (`pairs_ordered`), and
  /// the discordant pairs among those (`pairs_discordant_ordered`).
  int pairs_discordant = -1;
  int pairs_ordered = -1;
  int pairs_discordant_ordered = -1;
};

/// Squared total error (BROAD's 2·acos|w|, rad²) of one estimate against a reference, summed
/// per block: the scored samples (mask nonzero and finite, reference finite; all when `mask` is
/// empty) cut in time order into `blocks` contiguous blocks of equal count (±1), an estimate's
/// non-finite samples skipped. The blocks depend on the reference and mask only, so that two
/// estimates' blocks cover the same samples. Nothing when there are fewer scored samples than
/// blocks. Throws mimu::Error when sizes disagree or `blocks` < 2.
struct ErrorBlocks {
  std::vector<double> sum_sq;  ///< per block, rad²
  std::vector<int> count;      ///< samples summed per block
};
std::optional<ErrorBlocks> TotalErrorBlocks(const Trajectory& estimate, const Trajectory& reference,
                                            const VecX& mask, int blocks);

/// RMSE_a − RMSE_b over all blocks, deg, and its delete-one-block jackknife standard error
/// (Efron & Tibshirani, An Introduction to the Bootstrap, 1993, eq. 11.5), deg: leaving out
/// one contiguous block at a time keeps the errors' correlation within a block. NaN where a
/// set holds no sample (such a pair is never counted as ordered). Throws mimu::Error when the
/// block counts differ.
struct RmseDifference {
  double diff_deg = 0.0;
  double se_deg = 0.0;
};
RmseDifference DifferenceOfRmse(const ErrorBlocks& a, const ErrorBlocks& b);

/// A pair of methods counts as ordered by the trial when its RMSE difference exceeds this many
/// jackknife standard errors (2: about a 95 % two-sided interval).
inline constexpr double kOrderedPairSe = 2.0;
/// Default blocks for the jackknife: 10 contiguous blocks, 10–40 s each on BROAD's trials.
inline constexpr int kPairBlocks = 10;

/// What the pair columns of ReferenceQualityTable mean, one sentence with the constants above
/// (for the CLI's and the report's explanations).
std::string PairDeterminacyDescription();

/// Fills each row's pair determinacy from the methods' error blocks against the optical
/// reference, `blocks[trial][method]` (the row's methods must all be there; rows whose trial
/// is absent, e.g. a movement phase shorter than the blocks, are left at −1 and shown as "-").
/// Discordant: the optical and smoother RMSEs order the pair differently (an exact tie in one list
/// and not the other counts as discordant).
void AddPairDeterminacy(std::vector<ReferenceQualityRow>& rows,
                        const std::map<std::string, std::map<std::string, ErrorBlocks>>& blocks);

/// One row per trial from runs scored against the optical reference (`optical`, aligned
/// figures when `aligned`) and the same methods scored against the smoother (`smoother`,
/// as given). The runs must hold the same trials in the same order.
std::vector<ReferenceQualityRow> CompareReferences(const std::vector<BroadRunResult>& optical,
                                                   const std::vector<BroadRunResult>& smoother,
                                                   bool aligned);

/// The paper tests' counterpart, one row per test: each filter's max(roll, pitch, yaw) RMSE
/// (seed means, all samples) against the truth and against the smoother's estimate of the same
/// logs (EvaluatePaperTests with "smoother" among the methods). Empty without the smoother.
std::vector<ReferenceQualityRow> PaperReferenceQuality(const PaperEvaluation& e);

/// A text table: trial, ρ, mean |Δ| (BROAD rows: and its heading and inclination parts) and
/// each method's two RMSEs (columns "<method> <reference>" and "<method> smoother"); then the
/// means of ρ and the |Δ|s.
std::string FormatReferenceQuality(const std::vector<ReferenceQualityRow>& rows,
                                   const std::string& reference = "optical");
/// The same as a TextTable (header only when `rows` is empty).
TextTable ReferenceQualityTable(const std::vector<ReferenceQualityRow>& rows,
                                const std::string& reference = "optical");
nlohmann::json ToJson(const std::vector<ReferenceQualityRow>& rows);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_REFERENCE_QUALITY_H_
