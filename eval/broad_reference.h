// Published reference figures on the BROAD trials, to compare an estimator against: offline
// VQF (Laidig & Seel 2023, its C++ implementation, default parameters, 9-axis) run on the
// dataset's files and scored with BROAD's metrics (movement phase, as given). Source: the table
// "Reference figures on these files" of ../shared/broad/README.md; degrees.
#ifndef MIMU_EVAL_BROAD_REFERENCE_H_
#define MIMU_EVAL_BROAD_REFERENCE_H_

#include <map>
#include <string>
#include <vector>

namespace mimu::eval {

/// Total / heading / inclination RMSE, deg.
struct VqfFigures {
  double total = 0.0, heading = 0.0, inclination = 0.0;
};

/// Offline VQF per trial (file stem, e.g. "02_undisturbed_slow_rotation_B"), 14 trials.
const std::map<std::string, VqfFigures>& OfflineVqfFigures();
/// The README's mean row over those 14 trials (its rounding, not the mean of the rounded rows).
VqfFigures OfflineVqfMean();
/// The VQF mean over `trials` (names without a figure are skipped): the README's mean row when
/// they are exactly its 14 trials, else the mean of their rows; {NaN, NaN, NaN} for none.
VqfFigures OfflineVqfMeanOver(const std::vector<std::string>& trials);

}  // namespace mimu::eval

#endif  // MIMU_EVAL_BROAD_REFERENCE_H_
