// mimukit's online orientation filters (Fan, Li, Liu 2018, Sensors 18:76, Section 2.4 and
// Table 1): their names, their typed configuration, and the batch helper that runs one over a
// whole log. The per-sample interface is OrientationFilter (orientation_filter.h).
//
// Methods (one file pair each):
//   gda     Madgwick 2011 MARG gradient descent (gda.h)
//   iecf    Madgwick 2014 revised AHRS / x-io Fusion, 9-axis (iecf.h)
//   iecf6   the same on accelerometer and gyroscope only (iecf.h)
//   dlkf    dual linear Kalman filter + TRIAD, Ligorio & Sabatini (dlkf.h)
//   ekf     7-state quaternion + gyro-bias EKF (ekf.h)
//   mahony  Mahony 2008 explicit complementary filter (mahony.h)
// Shared parts: gyro-bias low-pass (bias_lowpass.h, Eq. 11–12), threshold magnetic rejection
// (mag_rejection.h, Eq. 9–10), and, internal to the library, the accelerometer rejection test
// (filter_common.h).
//
// Parameters: each filter has a Params struct whose defaults are the paper's (Table 1; preset
// kPaper) and a BroadPreset() tuned on the BROAD trials (preset kBroad, docs/tuning.md). Each
// Params struct has one field list, Visit(), that names its JSON keys and ranges; reading JSON
// into a FilterConfig (and the "preset" and "init_average_s" keys) is done at the edge, by
// eval::FilterConfigFromJson (eval/filter_config.h).
#ifndef MIMU_FILTERS_FILTER_H_
#define MIMU_FILTERS_FILTER_H_

#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/conventions.h"
#include "core/types.h"
#include "filters/dlkf.h"
#include "filters/ekf.h"
#include "filters/gda.h"
#include "filters/iecf.h"
#include "filters/mahony.h"
#include "filters/orientation_filter.h"

namespace mimu::filters {

/// The online filters, in the toolkit's fixed order.
enum class FilterMethod { kGda, kIecf, kIecf6, kDlkf, kEkf, kMahony };

/// The method's name: "gda", "iecf", "iecf6", "dlkf", "ekf" or "mahony".
const char* FilterMethodName(FilterMethod method);
/// The method of a name, or nullopt for an unknown name.
std::optional<FilterMethod> FindFilterMethod(const std::string& name);
/// The method of a name; throws mimu::Error on an unknown name, listing the known ones.
FilterMethod ParseFilterMethod(const std::string& name);

/// Every method, in the fixed order above.
const std::vector<FilterMethod>& FilterMethods();
/// The 9-axis methods (those using the magnetometer): gda, iecf, dlkf, ekf, mahony.
const std::vector<FilterMethod>& NineAxisFilterMethods();
/// True for the methods of NineAxisFilterMethods().
bool IsNineAxis(FilterMethod method);
/// The names of `methods`, in their order (e.g. for a command line's list of choices).
std::vector<std::string> FilterMethodNames(const std::vector<FilterMethod>& methods);

/// The named default sets of every filter's params: kPaper = the Params defaults (the paper's
/// Table 1), kBroad = Params::BroadPreset().
enum class FilterPreset { kPaper, kBroad };

/// One Params struct per filter; iecf and iecf6 share IecfParams.
using FilterParams = std::variant<GdaParams, IecfParams, DlkfParams, EkfParams, MahonyParams>;

/// Everything RunFilter needs besides the log: the method, its params (the alternative of
/// `params` must be the method's Params struct; a mismatch is a programmer error) and the
/// initial averaging window.
struct FilterConfig {
  /// Default kMahony, the smoother's initialiser.
  FilterMethod method = FilterMethod::kMahony;
  FilterParams params = MahonyParams();
  /// Length of RunFilter's initial averaging of acc/mag, s (>= 0), default 1: the static start
  /// of a log, averaged against noise; 0 = first sample only.
  double init_average_s = 1.0;
};

/// The config of `method` with the preset's params (iecf6: IecfParams with
/// use_magnetometer = false) and the default init_average_s.
FilterConfig DefaultFilterConfig(FilterMethod method, FilterPreset preset = FilterPreset::kPaper);

/// The filter of `config` with sample time dt (s). Throws mimu::Error when dt is not positive
/// and finite.
std::unique_ptr<OrientationFilter> MakeFilter(const FilterConfig& config, double dt);

/// Runs a filter over a whole log and returns a Trajectory on the log's timestamps with
/// gyr_bias and extra columns mag_rejected and acc_rejected (0/1).
///
/// Initialisation: from q_init when given; otherwise from the mean accelerometer and
/// magnetometer readings over the initial rest period (samples whose gyro rate stays below
/// 3°/s, at most config.init_average_s seconds). The initial orientation is q_0 (output row 0);
/// Update() runs from sample 1 on. dt is the log's mean sample interval. Throws mimu::Error on
/// a log of fewer than 2 samples, or a 9-axis method on a log whose magnetometer reads zero
/// throughout.
Trajectory RunFilter(const FilterConfig& config, const ImuLog& log, const Quat* q_init = nullptr);

}  // namespace mimu::filters

#endif  // MIMU_FILTERS_FILTER_H_
