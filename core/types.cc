#include "core/types.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <sstream>

#include "core/error.h"

namespace mimu {
namespace {

void CheckRows(const std::string& source, const char* what, Eigen::Index rows, Eigen::Index n) {
  if (rows != n) {
    std::ostringstream os;
    os << source << ": " << what << " has " << rows << " rows, expected " << n;
    throw Error(os.str());
  }
}

void CheckIncreasing(const std::string& source, const VecX& t) {
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i])) {
      throw Error(source + ": sample " + std::to_string(i) + ": timestamp is not finite");
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      std::ostringstream os;
      os.precision(17);
      os << source << ": sample " << i << ": timestamp " << t[i]
         << (t[i] == t[i - 1] ? " duplicates" : " is before") << " the previous one " << t[i - 1];
      throw Error(os.str());
    }
  }
}

void CheckFinite(const std::string& source, const char* what, const MatX3& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (!m.row(i).allFinite()) {
      throw Error(source + ": sample " + std::to_string(i) + ": " + what + " is not finite");
    }
  }
}

}  // namespace

double ImuLog::MeanDt() const {
  CHECK_GE(t.size(), 2) << "MeanDt needs at least two samples";
  return (t[t.size() - 1] - t[0]) / static_cast<double>(t.size() - 1);
}

void ImuLog::Validate(const std::string& source) const {
  const Eigen::Index n = t.size();
  CheckRows(source, "gyr", gyr.rows(), n);
  CheckRows(source, "acc", acc.rows(), n);
  if (has_mag()) CheckRows(source, "mag", mag.rows(), n);
  CheckIncreasing(source, t);
  CheckFinite(source, "gyr", gyr);
  CheckFinite(source, "acc", acc);
  CheckFinite(source, "mag", mag);
}

void NamedColumns::Set(const std::string& name, const VecX& values) {
  for (auto& c : columns) {
    if (c.first == name) {
      c.second = values;
      return;
    }
  }
  columns.emplace_back(name, values);
}

const VecX* NamedColumns::Find(const std::string& name) const {
  for (const auto& c : columns) {
    if (c.first == name) return &c.second;
  }
  return nullptr;
}

void Trajectory::Resize(int n) {
  t.setZero(n);
  q_wxyz.resize(n, 4);
  q_wxyz.setZero();
  q_wxyz.col(0).setOnes();
  gyr_bias.resize(0, 3);
  extra.columns.clear();
}

void Trajectory::Validate(const std::string& source) const {
  const Eigen::Index n = t.size();
  CheckRows(source, "orientation", q_wxyz.rows(), n);
  if (has_bias()) CheckRows(source, "gyr_bias", gyr_bias.rows(), n);
  for (const auto& c : extra.columns) CheckRows(source, c.first.c_str(), c.second.size(), n);
  CheckIncreasing(source, t);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto row = q_wxyz.row(i);
    if (row.hasNaN()) continue;  // a gap
    if (!row.allFinite() || std::abs(row.norm() - 1.0) > 1e-6) {
      std::ostringstream os;
      os << source << ": sample " << i << ": quaternion is not unit (norm " << row.norm() << ")";
      throw Error(os.str());
    }
  }
}

Vec3 Calibration::MagHardIronAt(double t) const {
  // Segments are sorted and disjoint (ValidateHardIronSegments): the last starting at or before
  // t is the only one that can contain it.
  const auto it =
      std::upper_bound(mag_hard_iron_segments.begin(), mag_hard_iron_segments.end(), t,
                       [](double time, const MagHardIronSegment& s) { return time < s.t_start_s; });
  if (it == mag_hard_iron_segments.begin()) return mag_hard_iron;
  const MagHardIronSegment& s = *std::prev(it);
  return t <= s.t_end_s ? s.hard_iron : mag_hard_iron;
}

void Calibration::ValidateHardIronSegments(const std::string& source) const {
  for (size_t i = 0; i < mag_hard_iron_segments.size(); ++i) {
    const MagHardIronSegment& s = mag_hard_iron_segments[i];
    std::ostringstream os;
    os << source << ": segment " << i << ": ";
    if (!std::isfinite(s.t_start_s) || !std::isfinite(s.t_end_s) || !s.hard_iron.allFinite()) {
      os << "non-finite t_start_s, t_end_s or hard_iron";
      throw Error(os.str());
    }
    if (s.t_end_s < s.t_start_s) {
      os << "t_end_s " << s.t_end_s << " is before t_start_s " << s.t_start_s;
      throw Error(os.str());
    }
    if (i > 0 && !(s.t_start_s > mag_hard_iron_segments[i - 1].t_end_s)) {
      os << "t_start_s " << s.t_start_s << " is not after the previous segment's t_end_s "
         << mag_hard_iron_segments[i - 1].t_end_s << " (segments must be sorted and not overlap)";
      throw Error(os.str());
    }
  }
}

ImuLog Calibration::Apply(const ImuLog& raw) const {
  ImuLog out = raw;
  out.gyr = (raw.gyr.rowwise() - gyr_bias.transpose()) * gyr_scale.transpose();
  out.acc = (raw.acc.rowwise() - acc_bias.transpose()) * acc_scale.transpose();
  if (raw.has_mag()) {
    const Mat3 M = QuatToMatrix(q_imu_mag) * mag_soft_iron;
    out.mag = (raw.mag.rowwise() - mag_hard_iron.transpose()) * M.transpose();
    if (!mag_hard_iron_segments.empty()) {
      ValidateHardIronSegments("calibration");
      for (int i = 0; i < raw.mag.rows(); ++i) {
        const Vec3 b = MagHardIronAt(raw.t[i]);
        out.mag.row(i) = (M * (raw.mag.row(i).transpose() - b)).transpose();
      }
    }
  }
  return out;
}

ImuLog Calibration::Invert(const ImuLog& cal) const {
  ImuLog out = cal;
  out.gyr = (cal.gyr * gyr_scale.inverse().transpose()).rowwise() + gyr_bias.transpose();
  out.acc = (cal.acc * acc_scale.inverse().transpose()).rowwise() + acc_bias.transpose();
  if (cal.has_mag()) {
    const Mat3 M = QuatToMatrix(q_imu_mag) * mag_soft_iron;
    const Mat3 M_inv = M.inverse();
    out.mag = (cal.mag * M_inv.transpose()).rowwise() + mag_hard_iron.transpose();
    if (!mag_hard_iron_segments.empty()) {
      ValidateHardIronSegments("calibration");
      for (int i = 0; i < cal.mag.rows(); ++i) {
        out.mag.row(i) = (M_inv * cal.mag.row(i).transpose() + MagHardIronAt(cal.t[i])).transpose();
      }
    }
  }
  return out;
}

Trajectory ConcatTrajectories(const std::vector<Trajectory>& parts) {
  Trajectory out;
  if (parts.empty()) return out;
  int n = 0;
  for (const Trajectory& p : parts) {
    if (p.has_bias() != parts[0].has_bias() ||
        p.extra.columns.size() != parts[0].extra.columns.size()) {
      throw Error("joining trajectories: the parts carry different columns");
    }
    for (const auto& c : parts[0].extra.columns) {
      if (!p.extra.Has(c.first)) {
        throw Error("joining trajectories: a part lacks the column '" + c.first + "'");
      }
    }
    n += p.size();
  }
  out.t.resize(n);
  out.q_wxyz.resize(n, 4);
  out.gyr_bias.resize(parts[0].has_bias() ? n : 0, 3);
  std::vector<VecX> extra(parts[0].extra.columns.size(), VecX(n));
  int at = 0;
  for (const Trajectory& p : parts) {
    const int m = p.size();
    out.t.segment(at, m) = p.t;
    out.q_wxyz.middleRows(at, m) = p.q_wxyz;
    if (p.has_bias()) out.gyr_bias.middleRows(at, m) = p.gyr_bias;
    for (size_t c = 0; c < extra.size(); ++c) {
      extra[c].segment(at, m) = *p.extra.Find(parts[0].extra.columns[c].first);
    }
    at += m;
  }
  for (size_t c = 0; c < extra.size(); ++c)
    out.extra.Set(parts[0].extra.columns[c].first, extra[c]);
  return out;
}

}  // namespace mimu
