// BROAD .mat reader on matio. MATLAB stores matrices column-major; matio hands back the raw
// column-major buffer, which is converted to double here whatever the stored class.
#include "core/io/broad_mat.h"

#include <matio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/io/csv.h"

namespace mimu::io {
namespace {

/// Plausible sampling-rate range, Hz: BROAD records at ≈ 285.7 Hz; anything outside this is a
/// corrupted or foreign file rather than a real IMU.
constexpr double kMinSamplingRateHz = 1.0;
constexpr double kMaxSamplingRateHz = 100000.0;

struct MatCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

template <typename T>
void CopyAs(const void* data, size_t n, std::vector<double>* out) {
  const T* p = static_cast<const T*>(data);
  out->resize(n);
  for (size_t i = 0; i < n; ++i) (*out)[i] = static_cast<double>(p[i]);
}

/// Reads a real numeric 2-D variable into a column-major double buffer; rows/cols out.
std::vector<double> ReadNumeric(mat_t* mat, const std::string& path, const char* name, size_t* rows,
                                size_t* cols) {
  VarPtr var(Mat_VarRead(mat, name));
  if (!var) throw Error(path + ": variable '" + name + "' is missing or unreadable");
  if (var->rank != 2) {
    throw Error(path + ": variable '" + name + "' has rank " + std::to_string(var->rank) +
                ", expected a 2-D matrix");
  }
  if (var->isComplex) throw Error(path + ": variable '" + name + "' is complex, expected real");
  *rows = var->dims[0];
  *cols = var->dims[1];
  const size_t n = *rows * *cols;
  std::vector<double> out;
  if (n > 0 && var->data == nullptr) {
    throw Error(path + ": variable '" + name + "' has no data");
  }
  switch (var->class_type) {
    case MAT_C_DOUBLE:
      CopyAs<double>(var->data, n, &out);
      break;
    case MAT_C_SINGLE:
      CopyAs<float>(var->data, n, &out);
      break;
    case MAT_C_INT8:
      CopyAs<int8_t>(var->data, n, &out);
      break;
    case MAT_C_UINT8:
      CopyAs<uint8_t>(var->data, n, &out);
      break;
    case MAT_C_INT16:
      CopyAs<int16_t>(var->data, n, &out);
      break;
    case MAT_C_UINT16:
      CopyAs<uint16_t>(var->data, n, &out);
      break;
    case MAT_C_INT32:
      CopyAs<int32_t>(var->data, n, &out);
      break;
    case MAT_C_UINT32:
      CopyAs<uint32_t>(var->data, n, &out);
      break;
    case MAT_C_INT64:
      CopyAs<int64_t>(var->data, n, &out);
      break;
    case MAT_C_UINT64:
      CopyAs<uint64_t>(var->data, n, &out);
      break;
    default:
      throw Error(path + ": variable '" + name + "' is not a numeric matrix (matio class " +
                  std::to_string(static_cast<int>(var->class_type)) + ")");
  }
  return out;
}

std::string ShapeString(size_t r, size_t c) {
  return std::to_string(r) + " x " + std::to_string(c);
}

/// N x C matrix variable; N is fixed by the first one read (n == 0 means "take it").
Eigen::MatrixXd ReadMatrix(mat_t* mat, const std::string& path, const char* name, size_t cols,
                           size_t* n) {
  size_t r, c;
  std::vector<double> data = ReadNumeric(mat, path, name, &r, &c);
  // A vector stored as 1 x N is accepted for single-column variables.
  if (cols == 1 && r == 1 && c != 1) std::swap(r, c);
  if (c != cols || (*n != 0 && r != *n) || r == 0) {
    throw Error(path + ": variable '" + name + "' has shape " + ShapeString(r, c) + ", expected " +
                (*n ? std::to_string(*n) : std::string("N")) + " x " + std::to_string(cols));
  }
  *n = r;
  return Eigen::Map<const Eigen::MatrixXd>(data.data(), static_cast<Eigen::Index>(r),
                                           static_cast<Eigen::Index>(c));
}

template <class M>
void CheckFinite(const std::string& path, const char* name, const M& m) {
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    if (!m.row(i).allFinite()) {
      throw Error(path + ": variable '" + name + "' row " + std::to_string(i + 1) + " (sample " +
                  std::to_string(i) + ") is not finite");
    }
  }
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// The sampling rate and the IMU variables of an open BROAD file, checked, on t_k = k / rate.
ImuLog ReadImuVariables(mat_t* mat, const std::string& path, double* rate_hz) {
  size_t r, c;
  const std::vector<double> rate = ReadNumeric(mat, path, "sampling_rate", &r, &c);
  if (r * c != 1) {
    throw Error(path + ": variable 'sampling_rate' has shape " + ShapeString(r, c) +
                ", expected 1 x 1");
  }
  *rate_hz = rate[0];
  if (!(rate[0] >= kMinSamplingRateHz && rate[0] <= kMaxSamplingRateHz)) {
    std::ostringstream os;
    os << path << ": variable 'sampling_rate' = " << rate[0] << " Hz is not plausible";
    throw Error(os.str());
  }
  size_t n = 0;
  ImuLog imu;
  imu.gyr = ReadMatrix(mat, path, "imu_gyr", 3, &n);
  imu.acc = ReadMatrix(mat, path, "imu_acc", 3, &n);
  imu.mag = ReadMatrix(mat, path, "imu_mag", 3, &n);
  CheckFinite(path, "imu_gyr", imu.gyr);
  CheckFinite(path, "imu_acc", imu.acc);
  CheckFinite(path, "imu_mag", imu.mag);
  // BROAD has no time column: sample k is at t_k = k / sampling_rate (q_k after gyro sample k).
  const Eigen::Index N = static_cast<Eigen::Index>(n);
  imu.t.resize(N);
  for (Eigen::Index k = 0; k < N; ++k) imu.t[k] = static_cast<double>(k) / rate[0];
  return imu;
}

MatPtr OpenMat(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": file does not exist");
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) == 0) {
    throw Error(path + ": file is empty (not a MATLAB .mat file)");
  }
  MatPtr mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw Error(path + ": not a readable MATLAB .mat file");
  return mat;
}

}  // namespace

BroadTrial ReadBroadMat(const std::string& path) {
  MatPtr mat = OpenMat(path);
  BroadTrial trial;
  trial.name = std::filesystem::path(path).stem().string();
  trial.imu = ReadImuVariables(mat.get(), path, &trial.sampling_rate_hz);
  size_t n = static_cast<size_t>(trial.imu.size());
  const Eigen::MatrixXd quat = ReadMatrix(mat.get(), path, "opt_quat", 4, &n);
  const Eigen::MatrixXd pos = ReadMatrix(mat.get(), path, "opt_pos", 3, &n);
  const Eigen::MatrixXd movement = ReadMatrix(mat.get(), path, "movement", 1, &n);
  const Eigen::Index N = static_cast<Eigen::Index>(n);
  const VecX& t = trial.imu.t;

  trial.reference.t = t;
  trial.reference.q_wxyz = quat;  // BROAD stores [w x y z], the toolkit's row order
  trial.reference.gyr_bias.resize(0, 3);
  for (Eigen::Index i = 0; i < N; ++i) {
    auto row = trial.reference.q_wxyz.row(i);
    if (row.hasNaN()) {
      row.setConstant(std::numeric_limits<double>::quiet_NaN());  // lost tracking: a gap
      continue;
    }
    const double norm = row.norm();
    if (!std::isfinite(norm) || norm < 0.5 || norm > 1.5) {
      throw Error(path + ": variable 'opt_quat' row " + std::to_string(i + 1) +
                  " is not a unit quaternion");
    }
    row /= norm;  // stored in single-ish precision; normalise to satisfy Validate()'s 1e-6
  }
  for (Eigen::Index i = 0; i < N; ++i) {
    if (movement(i, 0) != 0.0 && movement(i, 0) != 1.0) {
      throw Error(path + ": variable 'movement' row " + std::to_string(i + 1) +
                  " is neither 0 nor 1");
    }
  }
  trial.reference.extra.Set("movement", movement.col(0));
  trial.opt_pos = pos;
  trial.imu.Validate(path);
  trial.reference.Validate(path);
  return trial;
}

BroadTrial SliceBroadTrial(const BroadTrial& trial, int first, int count) {
  const int n = trial.imu.size();
  if (first < 0 || count <= 0 || first + count > n) {
    throw Error(trial.name + ": sample range [" + std::to_string(first) + ", " +
                std::to_string(static_cast<long>(first) + count) + ") is empty or outside the " +
                std::to_string(n) + " samples of the trial");
  }
  BroadTrial out;
  out.name = trial.name;
  out.sampling_rate_hz = trial.sampling_rate_hz;
  out.imu.t = trial.imu.t.segment(first, count);
  out.imu.gyr = trial.imu.gyr.middleRows(first, count);
  out.imu.acc = trial.imu.acc.middleRows(first, count);
  out.imu.mag = trial.imu.has_mag() ? MatX3(trial.imu.mag.middleRows(first, count)) : MatX3(0, 3);
  out.reference.t = trial.reference.t.segment(first, count);
  out.reference.q_wxyz = trial.reference.q_wxyz.middleRows(first, count);
  out.reference.gyr_bias.resize(0, 3);
  for (const auto& c : trial.reference.extra.columns) {
    out.reference.extra.Set(c.first, c.second.segment(first, count));
  }
  out.opt_pos = trial.opt_pos.middleRows(first, count);
  return out;
}

bool IsMatFile(const std::string& path) {
  const std::string lower = Lower(path);
  return lower.size() >= 4 && lower.compare(lower.size() - 4, 4, ".mat") == 0;
}

ImuLog ReadBroadImu(const std::string& path) {
  MatPtr mat = OpenMat(path);
  double rate_hz = 0.0;
  ImuLog imu = ReadImuVariables(mat.get(), path, &rate_hz);
  imu.Validate(path);
  return imu;
}

ImuLog ReadImuAny(const std::string& path) {
  return IsMatFile(path) ? ReadBroadImu(path) : ReadImuCsv(path);
}

}  // namespace mimu::io
