// The Python module mimukit (extension _mimukit): the `mimu` subcommands' library calls with
// numpy arrays in and out. Each binding makes the calls its subcommand in apps/ makes, in the
// same order and with the same params readers, so a binding's result is the CLI's on the same
// input (python/tests check it against the built `mimu`).
//
// Python data (the toolkit's conventions, core/conventions.h):
//   IMU log     dict {"t": (N,), "gyr": (N,3) rad/s, "acc": (N,3) m/s², "mag": (N,3) µT or
//               absent}, or a path (imu.csv or a BROAD .mat), read as the CLI's --input.
//   trajectory  dict {"t": (N,), "q_wxyz": (N,4) q_earth_imu [w,x,y,z] (NaN rows: gaps),
//               "gyr_bias": (N,3) rad/s (optional), every other key a named (N,) column}, or a
//               trajectory CSV path.
//   mocap log   dict {"t": (N,) s on the mocap clock, "q_wxyz": (N,4) q_mocap_marker
//               (optional), "markers": (N,3M) m (optional)}, or a mocap CSV path.
//   params      dict (and/or keyword arguments) with the keys of the --params JSON, read by the
//               same strict reader; calibration a calib.json dict or path.
// mimu::Error becomes mimukit.Error (a ValueError and a RuntimeError) with the same message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "calib/alignment.h"
#include "calib/calibrate.h"
#include "core/error.h"
#include "core/imu_checks.h"
#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "core/signal.h"
#include "eval/aligned_scoring.h"
#include "eval/alignment_json.h"
#include "eval/calibration_json.h"
#include "eval/filter_config.h"
#include "eval/metrics.h"
#include "filters/filter.h"
#include "sim/scenario_id.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"
#include "smoother/smoother.h"

namespace py = pybind11;

namespace mimu::python {
namespace {

using io::Json;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// The Python classes created at import (module init): mimukit.Error and
/// mimukit.ImuCheckWarning.
PyObject* g_error_class = nullptr;
PyObject* g_imu_warning_class = nullptr;

// ---------------------------------------------------------------------------------------------
// Python objects <-> JSON

/// A Python value as JSON: dict (str keys), list/tuple, str, bool, int, float, None, and numpy
/// arrays and scalars (through tolist()). `where` names the value in errors.
Json ToJson(const py::handle& o, const std::string& where) {
  if (o.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(o)) return o.cast<bool>();
  if (py::isinstance<py::int_>(o)) return o.cast<long long>();
  if (py::isinstance<py::float_>(o)) return o.cast<double>();
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  if (py::isinstance<py::dict>(o)) {
    Json j = Json::object();
    for (const auto& kv : o.cast<py::dict>()) {
      if (!py::isinstance<py::str>(kv.first)) {
        throw Error(where + ": keys must be strings, got " +
                    py::repr(kv.first).cast<std::string>());
      }
      const std::string key = kv.first.cast<std::string>();
      j[key] = ToJson(kv.second, where + "." + key);
    }
    return j;
  }
  if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    Json j = Json::array();
    int i = 0;
    for (const auto& item : o) j.push_back(ToJson(item, where + "[" + std::to_string(i++) + "]"));
    return j;
  }
  if (py::hasattr(o, "tolist")) return ToJson(o.attr("tolist")(), where);  // numpy
  throw Error(where + ": cannot be written as JSON (a " +
              py::str(o.get_type().attr("__name__")).cast<std::string>() + ")");
}

py::object FromJson(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return py::none();
    case Json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case Json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case Json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case Json::value_t::number_float:
      return py::float_(j.get<double>());
    case Json::value_t::string:
      return py::str(j.get_ref<const std::string&>());
    case Json::value_t::array: {
      py::list l;
      for (const Json& v : j) l.append(FromJson(v));
      return std::move(l);
    }
    case Json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = FromJson(v);
      return std::move(d);
    }
    default:
      throw Error("internal: JSON value of an unsupported type");
  }
}

/// The params object of a call: `params` (a dict, a JSON file path or None) with the keyword
/// arguments laid over its top-level keys. The result is read by the params reader the CLI
/// uses, so unknown keys and bad values give its messages.
Json ParamsJson(const py::object& params, const py::kwargs& kwargs, const std::string& where) {
  Json j = Json::object();
  if (py::isinstance<py::str>(params)) {
    j = io::ReadJsonFile(params.cast<std::string>());
  } else if (!params.is_none()) {
    if (!py::isinstance<py::dict>(params)) {
      throw Error(where + " must be a dict, a JSON file path or None");
    }
    j = ToJson(params, where);
  }
  if (!j.is_object()) throw Error(where + " must be a JSON object");
  for (const auto& kv : kwargs) {
    const std::string key = kv.first.cast<std::string>();
    j[key] = ToJson(kv.second, where + "." + key);
  }
  return j;
}

// ---------------------------------------------------------------------------------------------
// numpy <-> Eigen

py::array_t<double> VecToPy(const VecX& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  auto m = a.mutable_unchecked<1>();
  for (Eigen::Index i = 0; i < v.size(); ++i) m(i) = v[i];
  return a;
}

py::array_t<double> MatToPy(const Eigen::MatrixXd& x) {
  py::array_t<double> a({static_cast<py::ssize_t>(x.rows()), static_cast<py::ssize_t>(x.cols())});
  auto m = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index k = 0; k < x.cols(); ++k) m(i, k) = x(i, k);
  return a;
}

std::string ShapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

Array AsArray(const py::handle& o, const std::string& where) {
  Array a = Array::ensure(o);  // null (error cleared) when numpy cannot make doubles of it
  if (!a) throw Error(where + ": not an array of numbers");
  return a;
}

/// A (N,) array (N = -1: any length).
VecX VecFromPy(const py::handle& o, const std::string& where, Eigen::Index n = -1) {
  const Array a = AsArray(o, where);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n)) {
    throw Error(where + ": must be an array of shape (" + (n >= 0 ? std::to_string(n) : "N") +
                ",), got shape " + ShapeOf(a));
  }
  VecX v(a.shape(0));
  auto r = a.unchecked<1>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[i] = r(i);
  return v;
}

/// A (N, cols) array; cols = -1: any number of columns.
Eigen::MatrixXd MatFromPy(const py::handle& o, const std::string& where, Eigen::Index n,
                          Eigen::Index cols) {
  const Array a = AsArray(o, where);
  if (a.ndim() != 2 || a.shape(0) != n || (cols >= 0 && a.shape(1) != cols)) {
    throw Error(where + ": must be an array of shape (" + std::to_string(n) + ", " +
                (cols >= 0 ? std::to_string(cols) : "M") + "), got shape " + ShapeOf(a));
  }
  Eigen::MatrixXd m(a.shape(0), a.shape(1));
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t k = 0; k < a.shape(1); ++k) m(i, k) = r(i, k);
  return m;
}

/// The dict of an argument; throws naming the allowed keys on a key outside `keys` (when
/// `extra_columns` is false).
py::dict DictArg(const py::handle& o, const std::string& where,
                 const std::vector<std::string>& keys, bool extra_columns) {
  if (!py::isinstance<py::dict>(o)) throw Error(where + ": must be a dict or a file path");
  py::dict d = o.cast<py::dict>();
  if (!extra_columns) {
    for (const auto& kv : d) {
      const std::string k = py::str(kv.first).cast<std::string>();
      bool known = false;
      for (const auto& name : keys) known = known || k == name;
      if (!known) {
        std::string list;
        for (const auto& name : keys) list += (list.empty() ? "'" : ", '") + name + "'";
        throw Error(where + ": unknown key '" + k + "' (keys: " + list + ")");
      }
    }
  }
  return d;
}

bool Has(const py::dict& d, const char* key) { return d.contains(key) && !d[key].is_none(); }

// ---------------------------------------------------------------------------------------------
// IMU logs, trajectories, mocap logs

ImuLog ImuFromDict(const py::handle& o, const std::string& where) {
  const py::dict d = DictArg(o, where, {"t", "gyr", "acc", "mag"}, false);
  for (const char* key : {"t", "gyr", "acc"}) {
    if (!Has(d, key)) throw Error(where + ": missing key '" + key + "'");
  }
  ImuLog log;
  log.t = VecFromPy(d["t"], where + "['t']");
  const Eigen::Index n = log.t.size();
  log.gyr = MatFromPy(d["gyr"], where + "['gyr']", n, 3);
  log.acc = MatFromPy(d["acc"], where + "['acc']", n, 3);
  if (Has(d, "mag")) {
    log.mag = MatFromPy(d["mag"], where + "['mag']", n, 3);
  } else {
    log.mag.resize(0, 3);
  }
  if (n == 0) throw Error(where + ": no samples");
  log.Validate(where);
  return log;
}

py::dict ImuToPy(const ImuLog& log) {
  py::dict d;
  d["t"] = VecToPy(log.t);
  d["gyr"] = MatToPy(log.gyr);
  d["acc"] = MatToPy(log.acc);
  if (log.has_mag()) d["mag"] = MatToPy(log.mag);
  return d;
}

/// Plausibility findings as the CLI reports them (apps/commands.h ReadImuChecked, CheckCsvEnd):
/// each a mimukit.ImuCheckWarning, or under `strict` an error naming the first.
void ReportFindings(const std::vector<std::string>& findings, bool strict) {
  if (strict && !findings.empty()) {
    throw Error(
        findings.front() +
        (findings.size() > 1 ? " (and " + std::to_string(findings.size() - 1) + " more)" : "") +
        "; refused under strict=True");
  }
  for (const std::string& f : findings) {
    if (PyErr_WarnEx(g_imu_warning_class, f.c_str(), 1) != 0) throw py::error_already_set();
  }
}

/// A trajectory or mocap CSV's file finding (its last line without a newline), reported.
void CheckCsvEnd(const std::string& path, int rows, bool strict) {
  const std::string finding = DescribeUnterminatedCsv(path, rows);
  ReportFindings(finding.empty() ? std::vector<std::string>{} : std::vector<std::string>{finding},
                 strict);
}

/// An IMU log from a path (io::ReadImuAny) or a dict, checked as the CLI's ReadImuChecked
/// (apps/commands.h): each finding a mimukit.ImuCheckWarning, or under `strict` an error.
/// `label` becomes the source name in messages (the path when a path is given).
ImuLog ImuArg(const py::handle& o, const std::string& name, bool strict, std::string* label) {
  ImuLog log;
  std::vector<std::string> findings;
  if (py::isinstance<py::str>(o)) {
    *label = o.cast<std::string>();
    log = io::ReadImuAny(*label);
    findings = CheckImuFile(log, *label);
  } else {
    *label = name;
    log = ImuFromDict(o, name);
    findings = CheckImuLog(log, *label);
  }
  ReportFindings(findings, strict);
  return log;
}

/// A trajectory from a path (checked as the CLI's CheckCsvEnd) or a dict.
Trajectory TrajectoryArg(const py::handle& o, const std::string& where, bool strict,
                         std::string* label) {
  if (py::isinstance<py::str>(o)) {
    *label = o.cast<std::string>();
    Trajectory traj = io::ReadTrajectoryCsv(*label);
    CheckCsvEnd(*label, traj.size(), strict);
    return traj;
  }
  *label = where;
  const py::dict d = DictArg(o, where, {}, true);
  for (const char* key : {"t", "q_wxyz"}) {
    if (!Has(d, key)) throw Error(where + ": missing key '" + key + "'");
  }
  Trajectory traj;
  traj.t = VecFromPy(d["t"], where + "['t']");
  const Eigen::Index n = traj.t.size();
  if (n == 0) throw Error(where + ": no samples");
  traj.q_wxyz = MatFromPy(d["q_wxyz"], where + "['q_wxyz']", n, 4);
  traj.gyr_bias.resize(0, 3);
  for (const auto& kv : d) {
    const std::string k = py::str(kv.first).cast<std::string>();
    if (k == "t" || k == "q_wxyz") continue;
    if (k == "gyr_bias") {
      if (!kv.second.is_none()) traj.gyr_bias = MatFromPy(kv.second, where + "['gyr_bias']", n, 3);
      continue;
    }
    traj.extra.Set(k, VecFromPy(kv.second, where + "['" + k + "']", n));
  }
  traj.Validate(where);
  return traj;
}

py::dict TrajectoryToPy(const Trajectory& traj) {
  py::dict d;
  d["t"] = VecToPy(traj.t);
  d["q_wxyz"] = MatToPy(traj.q_wxyz);
  if (traj.has_bias()) d["gyr_bias"] = MatToPy(traj.gyr_bias);
  for (const auto& [name, values] : traj.extra.columns) d[py::str(name)] = VecToPy(values);
  return d;
}

/// A mocap log from a path (checked as the CLI's CheckCsvEnd) or a dict.
MocapLog MocapArg(const py::handle& o, const std::string& where, bool strict, std::string* label) {
  if (py::isinstance<py::str>(o)) {
    *label = o.cast<std::string>();
    MocapLog log = io::ReadMocapCsv(*label);
    CheckCsvEnd(*label, static_cast<int>(log.t.size()), strict);
    return log;
  }
  *label = where;
  const py::dict d = DictArg(o, where, {"t", "q_wxyz", "markers"}, false);
  if (!Has(d, "t")) throw Error(where + ": missing key 't'");
  MocapLog log;
  log.t = VecFromPy(d["t"], where + "['t']");
  const Eigen::Index n = log.t.size();
  if (n == 0) throw Error(where + ": no samples");
  log.q_wxyz.resize(0, 4);
  if (Has(d, "q_wxyz")) log.q_wxyz = MatFromPy(d["q_wxyz"], where + "['q_wxyz']", n, 4);
  log.markers.resize(n, 0);
  if (Has(d, "markers")) {
    log.markers = MatFromPy(d["markers"], where + "['markers']", n, -1);
    if (log.markers.cols() % 3 != 0) {
      throw Error(where + "['markers']: must have 3 columns per marker, got " +
                  std::to_string(log.markers.cols()));
    }
    if (log.markers.array().isInf().any()) {
      throw Error(where + "['markers']: infinite value (use NaN for a missing marker)");
    }
  }
  if (!log.has_orientation() && log.num_markers() == 0) {
    throw Error(where + ": needs 'q_wxyz' or 'markers'");
  }
  // The timestamps and quaternions carry a trajectory's checks (increasing t, unit or NaN rows).
  Trajectory as_traj;
  as_traj.t = log.t;
  as_traj.q_wxyz = log.has_orientation() ? MatX4(log.q_wxyz) : MatX4(MatX4::Zero(n, 4));
  if (!log.has_orientation()) as_traj.q_wxyz.col(0).setOnes();
  as_traj.gyr_bias.resize(0, 3);
  as_traj.Validate(where);
  return log;
}

py::dict MocapToPy(const MocapLog& log) {
  py::dict d;
  d["t"] = VecToPy(log.t);
  if (log.has_orientation()) d["q_wxyz"] = MatToPy(log.q_wxyz);
  if (log.num_markers() > 0) d["markers"] = MatToPy(log.markers);
  return d;
}

/// A calibration from a calib.json dict or path (io::CalibrationFromJson, as --calibration).
Calibration CalibrationArg(const py::handle& o) {
  if (py::isinstance<py::str>(o)) {
    const std::string path = o.cast<std::string>();
    return io::CalibrationFromJson(io::ReadJsonFile(path), path);
  }
  if (!py::isinstance<py::dict>(o)) throw Error("calibration: must be a dict or a file path");
  return io::CalibrationFromJson(ToJson(o, "calibration"), "calibration");
}

// ---------------------------------------------------------------------------------------------
// The bindings (apps/<subcommand>.cc each)

py::dict ReadImu(const std::string& path, bool strict) {
  std::string label;
  return ImuToPy(ImuArg(py::str(path), "imu", strict, &label));
}
py::dict ReadTrajectory(const std::string& path, bool strict) {
  std::string label;
  return TrajectoryToPy(TrajectoryArg(py::str(path), "trajectory", strict, &label));
}
py::dict ReadMocap(const std::string& path, bool strict) {
  std::string label;
  return MocapToPy(MocapArg(py::str(path), "mocap", strict, &label));
}

/// apps/convert.cc's reading.
py::dict ReadBroad(const std::string& path, int first_sample, int num_samples) {
  if (!io::IsMatFile(path)) throw Error(path + ": read_broad expects a BROAD .mat file");
  if (first_sample < 0 || num_samples < 0) {
    throw Error(path + ": first_sample and num_samples must be >= 0");
  }
  io::BroadTrial trial;
  {
    py::gil_scoped_release release;
    trial = io::ReadBroadMat(path);
    if (first_sample != 0 || num_samples != 0) {
      const int count = num_samples > 0 ? num_samples : trial.imu.size() - first_sample;
      trial = io::SliceBroadTrial(trial, first_sample, count);
    }
  }
  py::dict d;
  d["name"] = trial.name;
  d["sampling_rate_hz"] = trial.sampling_rate_hz;
  d["imu"] = ImuToPy(trial.imu);
  d["reference"] = TrajectoryToPy(trial.reference);
  d["opt_pos"] = MatToPy(trial.opt_pos);
  return d;
}

/// apps/simulate.cc without the files: the scenario's defaults with `params` applied.
py::dict Simulate(const std::string& scenario, uint64_t seed, std::optional<double> duration_s,
                  const py::object& params, const py::kwargs& kwargs) {
  const Json j = ParamsJson(params, kwargs, "params");
  sim::SimOutput out;
  {
    py::gil_scoped_release release;
    out = sim::RunScenario(scenario, seed, j, duration_s.value_or(-1.0));
  }
  py::dict d;
  d["imu"] = ImuToPy(out.imu);
  d["mocap"] = MocapToPy(out.mocap);
  d["truth"] = TrajectoryToPy(out.truth);
  d["truth_json"] = FromJson(sim::TruthJson(out));
  return d;
}

/// apps/apply_calibration.cc.
py::dict ApplyCalibration(const py::object& imu, const py::object& calibration, bool strict) {
  std::string label;
  const ImuLog raw = ImuArg(imu, "imu", strict, &label);
  const Calibration c = CalibrationArg(calibration);
  return ImuToPy(c.Apply(raw));
}

/// apps/calibrate.cc.
py::dict CalibrateLog(const py::object& imu, const std::string& mag_fit, bool no_gyro, bool no_mag,
                      bool no_acc, bool gyro_scale, bool strict, const py::object& params,
                      const py::kwargs& kwargs) {
  const calib::CalibrateParams p = io::ParamsFromJson<calib::CalibrateParams>(
      ParamsJson(params, kwargs, "params"), "calibrate params");
  calib::CalibrateOptions opt;
  bool known = false;
  std::string names;
  for (const auto& c : calib::MagFitTypeChoices()) {
    names += (names.empty() ? "" : ", ") + std::string(c.first);
    if (mag_fit == c.first) opt.mag_fit = c.second, known = true;
  }
  if (!known) throw Error("mag_fit must be one of " + names + ", got '" + mag_fit + "'");
  opt.gyroscope = !no_gyro;
  opt.magnetometer = !no_mag;
  opt.accelerometer = !no_acc;
  opt.gyro_scale = gyro_scale;
  std::string label;
  const ImuLog raw = ImuArg(imu, "imu", strict, &label);
  calib::CalibrationResult r;
  {
    py::gil_scoped_release release;
    r = calib::CalibrateFromLog(raw, opt, p);
  }
  return FromJson(eval::CalibrationResultToJson(r, p, label));
}

/// apps/filter.cc.
py::dict Filter(const py::object& imu, const std::string& method, const py::object& calibration,
                bool strict, const py::object& params, const py::kwargs& kwargs) {
  std::string label;
  ImuLog log = ImuArg(imu, "imu", strict, &label);
  Json j = ParamsJson(params, kwargs, "params");
  if (!calibration.is_none()) {
    const Calibration calib = CalibrationArg(calibration);
    log = calib.Apply(log);
    // As the CLI: a calibration that knows the local field supplies the filters' reference
    // (unless the params set it).
    if (calib.field_magnitude > 0.0) {
      Json& ref = j["mag_reference"];
      if (!ref.is_object()) ref = Json::object();
      if (!ref.contains("field_magnitude")) ref["field_magnitude"] = calib.field_magnitude;
      if (!ref.contains("dip_deg") && calib.dip_deg != 0.0) ref["dip_deg"] = calib.dip_deg;
    }
  }
  const filters::FilterConfig config = eval::FilterConfigFromJson(method, j);
  Trajectory traj;
  {
    py::gil_scoped_release release;
    traj = filters::RunFilter(config, log);
  }
  return TrajectoryToPy(traj);
}

/// apps/smooth.cc.
py::dict SmoothLog(const py::object& imu, const py::object& calibration, bool strict,
                   const py::object& params, const py::kwargs& kwargs) {
  std::string label;
  ImuLog log = ImuArg(imu, "imu", strict, &label);
  if (!calibration.is_none()) log = CalibrationArg(calibration).Apply(log);
  smoother::SmootherParams p = io::ParamsFromJson<smoother::SmootherParams>(
      ParamsJson(params, kwargs, "params"), "smoother params");
  // A calibration given fixes the magnetometer's: no self-calibration on top of it.
  if (!calibration.is_none()) {
    p.magnetometer.self_calibration.mode = smoother::SelfCalibrationMode::kOff;
  }
  smoother::SmootherResult r;
  {
    py::gil_scoped_release release;
    r = smoother::Smooth(log, p);
  }
  if (p.compute_covariance && r.knot_covariance.empty()) {
    throw Error(
        "the orientation covariance could not be computed (the problem is rank-deficient or "
        "could not be evaluated)");
  }
  Json summary = io::WriteParams(r.summary);
  summary["input"] = label;
  summary["samples"] = log.size();
  summary["params"] = io::WriteParams(p);
  py::dict d;
  d["trajectory"] = TrajectoryToPy(r.trajectory);
  d["summary"] = FromJson(summary);
  d["knot_t"] = VecToPy(r.knot_t);
  if (!r.knot_covariance.empty()) {
    const auto nk = static_cast<py::ssize_t>(r.knot_covariance.size());
    py::array_t<double> cov({nk, py::ssize_t{3}, py::ssize_t{3}});
    auto m = cov.mutable_unchecked<3>();
    for (py::ssize_t i = 0; i < nk; ++i)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) m(i, a, b) = r.knot_covariance[i](a, b);
    d["knot_covariance"] = cov;
  }
  return d;
}

/// apps/align.cc.
py::dict Align(const py::object& imu, const py::object& mocap, const py::object& calibration,
               bool estimate_drift, std::optional<double> time_offset_guess_s,
               const py::object& world_trajectory, bool strict, const py::object& params,
               const py::kwargs& kwargs) {
  calib::AlignmentParams p = io::ParamsFromJson<calib::AlignmentParams>(
      ParamsJson(params, kwargs, "params"), "align params");
  if (estimate_drift) p.body.estimate_drift = true;
  if (time_offset_guess_s) p.body.time_offset_guess_s = *time_offset_guess_s;
  Trajectory traj;
  const bool from_trajectory = p.world_source == calib::WorldSource::kFromTrajectory;
  if (from_trajectory) {
    if (world_trajectory.is_none()) {
      throw Error(
          "world_source 'from-trajectory' needs world_trajectory (a q_earth_imu "
          "trajectory on the IMU timestamps)");
    }
    std::string traj_label;
    traj = TrajectoryArg(world_trajectory, "world_trajectory", strict, &traj_label);
  } else if (!world_trajectory.is_none()) {
    throw Error("world_trajectory is only read with world_source 'from-trajectory'");
  }
  std::string imu_label, mocap_label;
  ImuLog log = ImuArg(imu, "imu", strict, &imu_label);
  if (!calibration.is_none()) log = CalibrationArg(calibration).Apply(log);
  const MocapLog m = MocapArg(mocap, "mocap", strict, &mocap_label);
  calib::AlignmentResult r;
  {
    py::gil_scoped_release release;
    r = calib::AlignMocap(log, m, p, from_trajectory ? &traj : nullptr);
  }
  py::dict d = FromJson(eval::AlignmentResultToJson(r, p, imu_label, mocap_label));
  d["reference"] = TrajectoryToPy(r.reference);
  return d;
}

/// apps/score.cc: eval::ScoreEstimate with the options named as here.
py::dict Score(const py::object& estimate, const py::object& reference, const py::object& imu,
               const std::string& mask_name, bool remove_heading_offset, bool remove_time_offset,
               bool aligned, bool strict) {
  eval::ScoreRequest q;
  q.estimate = TrajectoryArg(estimate, "estimate", strict, &q.estimate_name);
  q.reference = TrajectoryArg(reference, "reference", strict, &q.reference_name);
  ImuLog log;
  if (!imu.is_none()) {
    log = ImuArg(imu, "imu", strict, &q.imu_name);
    q.imu = &log;
  }
  q.mask = mask_name;
  q.remove_heading_offset = remove_heading_offset;
  q.remove_time_offset = remove_time_offset;
  q.aligned = aligned;
  q.python_names = true;
  eval::OrientationMetrics m;
  {
    py::gil_scoped_release release;
    m = eval::ScoreEstimate(q);
  }
  return FromJson(m.ToJson());
}

// ---------------------------------------------------------------------------------------------
// Docstrings

constexpr char kModuleDoc[] =
    R"(mimukit: offline calibration and smoothing of magnetic-inertial sensors.

Each function makes the library calls of the `mimu` subcommand of the same name, so its result
equals the CLI's on the same input. Conventions (as the toolkit's files, core/conventions.h):

* Quaternions are Hamilton, arrays [w, x, y, z]; an orientation q_earth_imu maps IMU-frame
  vectors to the earth frame ENU (x east, y north, z up); gravity is [0, 0, -g].
* Units SI: t in s, gyroscope rad/s, accelerometer m/s² (specific force: +g up at rest),
  magnetometer µT (or the normalised units a calibration says); Euler angles ZYX.
* q_k is the orientation at t_k after gyro sample k.

Data:

* IMU log: dict {"t": (N,), "gyr": (N,3), "acc": (N,3), "mag": (N,3) or absent}, or the path
  of an imu.csv or BROAD .mat (as the CLI's --input).
* trajectory: dict {"t": (N,), "q_wxyz": (N,4) (NaN rows: gaps), "gyr_bias": (N,3) rad/s
  (optional), every other key one named (N,) column (e.g. "movement", "mag_rejected")}, or
  the path of a trajectory CSV.
* mocap log: dict {"t": (N,) mocap clock, "q_wxyz": (N,4) q_mocap_marker and/or "markers":
  (N,3M) m, NaN where unseen}, or the path of a mocap CSV.
* params: a dict (or a JSON file path) with the keys of the subcommand's --params JSON
  (`mimu params ...` lists them), plus keyword arguments laid over its top-level keys. They are
  read by the CLI's strict reader: unknown keys, wrong types and bad ranges raise
  mimukit.Error with the CLI's message (without the --params file name in front).
* calibration: a calib.json dict (as calibrate() returns) or its path.

Errors in the input raise mimukit.Error (a ValueError and a RuntimeError) with the message the
CLI prints after "mimu: error: ". An IMU log's plausibility findings (units, gaps, saturation),
and any CSV input whose last line has no newline (cut short?), are issued as
mimukit.ImuCheckWarning, or raise with strict=True (the CLI's --strict).
)";

constexpr char kReadImuDoc[] =
    R"(The IMU log dict of an imu.csv or of the IMU part of a BROAD .mat (t_k = k / sampling_rate), read
and checked as `mimu`'s --input: plausibility findings (units, gaps, saturation, a last line
without a newline) are mimukit.ImuCheckWarning, or raise with strict=True.)";

constexpr char kReadTrajectoryDoc[] =
    R"(The trajectory dict of a trajectory CSV (t, qw..qz, optional gyr_bias_x..z, named columns), read
as `mimu score` reads it: a last line without a newline (cut short?) is a
mimukit.ImuCheckWarning, or raises with strict=True.)";

constexpr char kReadMocapDoc[] =
    R"(The mocap log dict of a mocap CSV (t, optional qw..qz, optional m<k>_x/_y/_z), read as
`mimu align --mocap` reads it: a last line without a newline is a mimukit.ImuCheckWarning, or
raises with strict=True.)";

constexpr char kReadBroadDoc[] =
    R"(A BROAD trial (.mat; Laidig et al. 2021, CC BY 4.0) as `mimu convert` reads it:
{"name": file stem, "sampling_rate_hz": float, "imu": IMU log (t_k = k / rate; rad/s, m/s², µT),
 "reference": trajectory (optical q_earth_imu on the IMU timestamps, NaN rows where the markers
 were lost, column "movement" 1 where errors are evaluated), "opt_pos": (N,3) m}.
first_sample / num_samples (0 = to the end) cut an excerpt that keeps t_k = k / rate.)";

constexpr char kSimulateDoc[] =
    R"(`mimu simulate` without the files: scenario one of mimukit.SCENARIOS (tests A-E of Fan et al.
2018, "calibration", "alignment"); seed the random seed (same seed = same sensor and rig);
duration in s (None: the scenario's); params / kwargs the --params sections (rate_hz, motion,
gyroscope, accelerometer, magnetometer, field, mocap, scenario; the section "scenario" only
through params=, since the first argument has that name).
Returns {"imu": raw IMU log (imu.csv), "mocap": mocap log (mocap.csv), "truth": trajectory
(truth.csv: true q_earth_imu, gyr_bias, mag_true_x/y/z, mag_disturbed, pos_x/y/z, rest),
"truth_json": dict (truth.json: true calibration, which filter/smooth take as calibration=,
alignment, sensor errors, events, effective params)}.)";

constexpr char kApplyCalibrationDoc[] =
    R"(`mimu apply-calibration`: the calibrated copy of a raw log,
gyr = S_g (gyr_raw - b_g), acc = S_a (acc_raw - b_a), mag = R_imu_mag A (mag_raw - b).
The input is not modified.)";

constexpr char kCalibrateDoc[] =
    R"(`mimu calibrate`: magnetometer hard/soft iron, rotation to the IMU and dip; accelerometer bias
and scale from static poses; gyroscope bias (and with gyro_scale=True its scale). mag_fit and
the flags are the CLI's options; params / kwargs the --params keys (static_poses, magnetometer,
gyroscope_scale, accelerometer). Returns the calib.json dict, which filter(), smooth(),
align() and apply_calibration() take as calibration=. Raises mimukit.Error on a refusal.)";

constexpr char kFilterDoc[] =
    R"(`mimu filter`: one online filter over the log. method one of mimukit.FILTER_METHODS ("gda",
"iecf", "iecf6", "dlkf", "ekf", "mahony"); calibration applied first (its field magnitude and
dip become the filter's mag_reference unless the params set it); params / kwargs the --params
keys ("preset": "paper" | "broad", "init_average_s", and the method's fields; `mimu params
filter --method M`). Returns q_earth_imu per sample, gyr_bias (rad/s) and the 0/1 columns
mag_rejected and acc_rejected.)";

constexpr char kSmoothDoc[] =
    R"(`mimu smooth`: the Ceres batch smoother over the whole log. calibration applied first (and the
magnetometer self-calibration then off); params / kwargs the --params keys (`mimu params
smoother`; compute_covariance=True is the CLI's --covariance).
Returns {"trajectory": q_earth_imu per sample, gyr_bias (rad/s), mag_disturbed,
mag_compensated, acc_disturbed, rest; "summary": the --summary JSON (with "input", "samples",
"params"); "knot_t": (K,) s; "knot_covariance": (K,3,3) rad², earth frame, when computed}.)";

constexpr char kAlignDoc[] =
    R"(`mimu align`: the marker cluster's rotation to the IMU, the time offset (t_mocap = (1 + drift)
t_imu + offset) and optionally the clock drift, the gyro bias, and the mocap world's rotation
to ENU. estimate_drift / time_offset_guess (s) are the CLI's --estimate-drift /
--time-offset-guess; params / kwargs the --params keys (orientation_from, markers, body,
world_source "from-imu" | "from-trajectory" | "none", world, max_gap_s); world_trajectory the
q_earth_imu trajectory on the IMU timestamps that world_source "from-trajectory" needs.
Returns the alignment.json dict plus "reference": the mocap as q_earth_imu on the IMU
timestamps (--reference; NaN rows: gaps).)";

constexpr char kScoreDoc[] =
    R"(`mimu score --json`: BROAD's total / heading / inclination RMSEs and the paper's roll / pitch /
yaw RMSEs (deg), overall and split static / dynamic at 20 °/s, of an estimate against a
reference resampled onto the estimate's timestamps. mask "movement" (the reference's column
movement == 1), "all", or "auto" (movement when present); imu the gyro log on the estimate's
timestamps (the static/dynamic split; needed by remove_time_offset and aligned, which remove
the IMU's lag behind the reference and, aligned, the constant earth and sensor rotations).)";

}  // namespace
}  // namespace mimu::python

PYBIND11_MODULE(_mimukit, m) {
  using namespace mimu;          // NOLINT: the module's body only
  using namespace mimu::python;  // NOLINT
  m.doc() = kModuleDoc;
  // mimukit.Error: bad input or I/O; a ValueError (what Python callers catch for bad input) and
  // a RuntimeError (mimu::Error is a std::runtime_error).
  py::tuple bases = py::make_tuple(py::reinterpret_borrow<py::object>(PyExc_ValueError),
                                   py::reinterpret_borrow<py::object>(PyExc_RuntimeError));
  g_error_class = PyErr_NewExceptionWithDoc(
      "mimukit.Error", "Bad input or I/O failure; the message is the mimu CLI's.", bases.ptr(),
      nullptr);
  m.add_object("Error", py::handle(g_error_class));
  g_imu_warning_class = PyErr_NewExceptionWithDoc(
      "mimukit.ImuCheckWarning",
      "A plausibility finding on an input (an IMU log's unit, gap or saturation; a CSV whose "
      "last line has no newline); strict=True refuses the input.",
      PyExc_UserWarning, nullptr);
  m.add_object("ImuCheckWarning", py::handle(g_imu_warning_class));
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(g_error_class, e.what());
    }
  });

  m.attr("__version__") = MIMU_VERSION;
  m.attr("FILTER_METHODS") = filters::FilterMethodNames(filters::FilterMethods());
  m.attr("SCENARIOS") = sim::ScenarioNames();

  m.def("read_imu", &ReadImu, kReadImuDoc, py::arg("path"), py::arg("strict") = false);
  m.def("read_trajectory", &ReadTrajectory, kReadTrajectoryDoc, py::arg("path"),
        py::arg("strict") = false);
  m.def("read_mocap", &ReadMocap, kReadMocapDoc, py::arg("path"), py::arg("strict") = false);
  m.def("read_broad", &ReadBroad, kReadBroadDoc, py::arg("path"), py::arg("first_sample") = 0,
        py::arg("num_samples") = 0);
  m.def("simulate", &Simulate, kSimulateDoc, py::arg("scenario"), py::arg("seed") = 1,
        py::arg("duration") = py::none(), py::arg("params") = py::none());
  m.def("apply_calibration", &ApplyCalibration, kApplyCalibrationDoc, py::arg("imu"),
        py::arg("calibration"), py::arg("strict") = false);
  m.def("calibrate", &CalibrateLog, kCalibrateDoc, py::arg("imu"), py::arg("mag_fit") = "auto",
        py::arg("no_gyro") = false, py::arg("no_mag") = false, py::arg("no_acc") = false,
        py::arg("gyro_scale") = false, py::arg("strict") = false, py::arg("params") = py::none());
  m.def("filter", &Filter, kFilterDoc, py::arg("imu"), py::arg("method"),
        py::arg("calibration") = py::none(), py::arg("strict") = false,
        py::arg("params") = py::none());
  m.def("smooth", &SmoothLog, kSmoothDoc, py::arg("imu"), py::arg("calibration") = py::none(),
        py::arg("strict") = false, py::arg("params") = py::none());
  m.def("align", &Align, kAlignDoc, py::arg("imu"), py::arg("mocap"),
        py::arg("calibration") = py::none(), py::arg("estimate_drift") = false,
        py::arg("time_offset_guess") = py::none(), py::arg("world_trajectory") = py::none(),
        py::arg("strict") = false, py::arg("params") = py::none());
  m.def("score", &Score, kScoreDoc, py::arg("estimate"), py::arg("reference"),
        py::arg("imu") = py::none(), py::arg("mask") = "auto",
        py::arg("remove_heading_offset") = false, py::arg("remove_time_offset") = false,
        py::arg("aligned") = false, py::arg("strict") = false);
}
