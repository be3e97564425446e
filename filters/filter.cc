#include "filters/filter.h"

#include <glog/logging.h>

#include <cmath>
#include <variant>

#include "core/error.h"

namespace mimu::filters {
namespace {

/// RunFilter's initial rest detection: samples whose gyro components all stay below this rate
/// are averaged for the initial acc/mag (same steady-state threshold as Eq. 12's ω_min).
constexpr double kInitRestRateRadS = 3.0 * kDegToRad;

/// The one table of method names, in FilterMethod's order.
struct MethodName {
  FilterMethod method;
  const char* name;
};
constexpr MethodName kMethodNames[] = {
    {FilterMethod::kGda, "gda"},   {FilterMethod::kIecf, "iecf"}, {FilterMethod::kIecf6, "iecf6"},
    {FilterMethod::kDlkf, "dlkf"}, {FilterMethod::kEkf, "ekf"},   {FilterMethod::kMahony, "mahony"},
};

/// The preset's params of one filter.
template <class P>
P PresetParams(FilterPreset preset) {
  return preset == FilterPreset::kBroad ? P::BroadPreset() : P();
}

/// config.params as the method's Params struct P (a mismatch is a programmer error).
template <class P>
const P& ParamsAs(const FilterConfig& config) {
  const P* p = std::get_if<P>(&config.params);
  CHECK(p != nullptr) << "FilterConfig for '" << FilterMethodName(config.method)
                      << "' holds the params of another filter (alternative "
                      << config.params.index() << ")";
  return *p;
}

/// The initial orientation of RunFilter without q_init: the mean acc/mag over the initial rest
/// period (at least the first sample), at most init_average_s seconds.
void InitializeFromRest(const ImuLog& log, double init_average_s, OrientationFilter* filter) {
  const bool has_mag = log.has_mag();
  Vec3 acc_sum = Vec3::Zero(), mag_sum = Vec3::Zero();
  int count = 0;
  for (int i = 0; i < log.size(); ++i) {
    if (i > 0 && (log.t[i] - log.t[0] > init_average_s ||
                  log.gyr.row(i).cwiseAbs().maxCoeff() > kInitRestRateRadS)) {
      break;
    }
    acc_sum += log.acc.row(i).transpose();
    if (has_mag) mag_sum += log.mag.row(i).transpose();
    ++count;
  }
  const Vec3 acc0 = acc_sum / count;
  const Vec3 mag0 = mag_sum / count;
  filter->Initialize(acc0, has_mag ? &mag0 : nullptr);
}

}  // namespace

const char* FilterMethodName(FilterMethod method) {
  for (const MethodName& m : kMethodNames) {
    if (m.method == method) return m.name;
  }
  LOG(FATAL) << "FilterMethod " << static_cast<int>(method) << " has no name";
  return "";  // not reached
}

std::optional<FilterMethod> FindFilterMethod(const std::string& name) {
  for (const MethodName& m : kMethodNames) {
    if (name == m.name) return m.method;
  }
  return std::nullopt;
}

FilterMethod ParseFilterMethod(const std::string& name) {
  if (const std::optional<FilterMethod> m = FindFilterMethod(name)) return *m;
  std::string known;
  for (const MethodName& m : kMethodNames)
    known += (known.empty() ? "" : ", ") + std::string(m.name);
  throw Error("unknown filter method '" + name + "' (known: " + known + ")");
}

const std::vector<FilterMethod>& FilterMethods() {
  static const std::vector<FilterMethod> kMethods = [] {
    std::vector<FilterMethod> out;
    for (const MethodName& m : kMethodNames) out.push_back(m.method);
    return out;
  }();
  return kMethods;
}

bool IsNineAxis(FilterMethod method) { return method != FilterMethod::kIecf6; }

const std::vector<FilterMethod>& NineAxisFilterMethods() {
  static const std::vector<FilterMethod> kMethods = [] {
    std::vector<FilterMethod> out;
    for (FilterMethod m : FilterMethods()) {
      if (IsNineAxis(m)) out.push_back(m);
    }
    return out;
  }();
  return kMethods;
}

std::vector<std::string> FilterMethodNames(const std::vector<FilterMethod>& methods) {
  std::vector<std::string> names;
  for (FilterMethod m : methods) names.emplace_back(FilterMethodName(m));
  return names;
}

FilterConfig DefaultFilterConfig(FilterMethod method, FilterPreset preset) {
  FilterConfig c;
  c.method = method;
  switch (method) {
    case FilterMethod::kGda:
      c.params = PresetParams<GdaParams>(preset);
      break;
    case FilterMethod::kIecf:
    case FilterMethod::kIecf6: {
      IecfParams p = PresetParams<IecfParams>(preset);
      p.use_magnetometer = method == FilterMethod::kIecf;  // IECF6: Section 2.4.5
      c.params = p;
      break;
    }
    case FilterMethod::kDlkf:
      c.params = PresetParams<DlkfParams>(preset);
      break;
    case FilterMethod::kEkf:
      c.params = PresetParams<EkfParams>(preset);
      break;
    case FilterMethod::kMahony:
      c.params = PresetParams<MahonyParams>(preset);
      break;
  }
  return c;
}

std::unique_ptr<OrientationFilter> MakeFilter(const FilterConfig& config, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw Error(std::string("filter '") + FilterMethodName(config.method) +
                "': sample time must be positive, got " + std::to_string(dt));
  }
  // Params set in code get the ranges their field lists declare, as params read from JSON.
  std::visit(
      [&config](const auto& p) {
        io::CheckParams(p, std::string("filter '") + FilterMethodName(config.method) + "' params");
      },
      config.params);
  switch (config.method) {
    case FilterMethod::kGda:
      return std::make_unique<GdaFilter>(ParamsAs<GdaParams>(config), dt);
    case FilterMethod::kIecf:
    case FilterMethod::kIecf6:
      return std::make_unique<IecfFilter>(ParamsAs<IecfParams>(config), dt);
    case FilterMethod::kDlkf:
      return std::make_unique<DlkfFilter>(ParamsAs<DlkfParams>(config), dt);
    case FilterMethod::kEkf:
      return std::make_unique<EkfFilter>(ParamsAs<EkfParams>(config), dt);
    case FilterMethod::kMahony:
      return std::make_unique<MahonyFilter>(ParamsAs<MahonyParams>(config), dt);
  }
  LOG(FATAL) << "FilterMethod " << static_cast<int>(config.method) << " has no filter";
  return nullptr;  // not reached
}

Trajectory RunFilter(const FilterConfig& config, const ImuLog& log, const Quat* q_init) {
  const std::string method = FilterMethodName(config.method);
  const int n = log.size();
  if (n < 2) throw Error("filter '" + method + "': log has fewer than 2 samples");
  CHECK_GE(config.init_average_s, 0.0) << "filter '" << method << "'";
  const double dt = log.MeanDt();
  std::unique_ptr<OrientationFilter> filter = MakeFilter(config, dt);
  const bool has_mag = log.has_mag();
  // A zero sample is "no field measured" and skipped by every filter; a log that is zero
  // throughout would silently run a 9-axis method as 6-axis.
  if (has_mag && IsNineAxis(config.method) && log.mag.cwiseAbs().maxCoeff() == 0.0) {
    throw Error("filter '" + method +
                "': the magnetometer reads zero in every sample: give a log without a "
                "magnetometer no mag columns, or use a 6-axis method (iecf6)");
  }

  if (q_init != nullptr) {
    filter->Initialize(*q_init);
  } else {
    InitializeFromRest(log, config.init_average_s, filter.get());
  }

  Trajectory traj;
  traj.Resize(n);
  traj.t = log.t;
  traj.gyr_bias.resize(n, 3);
  VecX mag_rejected(n), acc_rejected(n);
  traj.set_q(0, filter->q());
  traj.gyr_bias.row(0) = filter->diagnostics().gyr_bias.transpose();
  mag_rejected[0] = 0.0;
  acc_rejected[0] = 0.0;
  for (int i = 1; i < n; ++i) {
    const Vec3 gyr = log.gyr.row(i).transpose();
    const Vec3 acc = log.acc.row(i).transpose();
    if (has_mag) {
      const Vec3 mag = log.mag.row(i).transpose();
      filter->Update(gyr, acc, &mag);
    } else {
      filter->Update(gyr, acc, nullptr);
    }
    traj.set_q(i, filter->q());
    const FilterDiagnostics& d = filter->diagnostics();
    traj.gyr_bias.row(i) = d.gyr_bias.transpose();
    mag_rejected[i] = d.mag_rejected ? 1.0 : 0.0;
    acc_rejected[i] = d.acc_rejected ? 1.0 : 0.0;
  }
  traj.extra.Set("mag_rejected", mag_rejected);
  traj.extra.Set("acc_rejected", acc_rejected);
  return traj;
}

}  // namespace mimu::filters
