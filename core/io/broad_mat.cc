// BROAD .mat reader on matio. MATLAB stores matrices column-major; matio hands back the raw
// column-major buffer, which is converted to double here whatever the stored class.
#include "core/io/broad_mat.h"

#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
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

/// Bytes of data one byte of a MAT file can hold: zlib inflates at most ~1032:1 (v7 files
/// compress variables), so a variable declaring more elements than this times the file size
/// is corrupt; refusing it keeps a forged header from making matio allocate without bound.
constexpr double kMaxBytesPerFileByte = 1100.0;

/// Throws when `name`'s declared dimensions cannot be backed by the file (see above), before
/// matio allocates for them. A missing variable is left to the read that follows.
void CheckDeclaredSize(mat_t* mat, const std::string& path, const char* name) {
  VarPtr info(Mat_VarReadInfo(mat, name));
  if (!info) return;
  std::error_code ec;
  const double file_bytes = static_cast<double>(std::filesystem::file_size(path, ec));
  double elements = 1.0;
  for (int i = 0; i < info->rank; ++i) elements *= static_cast<double>(info->dims[i]);
  if (info->rank < 0 || (info->rank > 0 && info->dims == nullptr) ||
      elements > kMaxBytesPerFileByte * file_bytes) {
    throw Error(path + ": variable '" + name + "' declares more elements than the file holds");
  }
}

/// Reads a real numeric 2-D variable into a column-major double buffer; rows/cols out.
std::vector<double> ReadNumeric(mat_t* mat, const std::string& path, const char* name, size_t* rows,
                                size_t* cols) {
  CheckDeclaredSize(mat, path, name);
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

/// The 128-byte header of a MATLAB 5 MAT-file (also v7, compressed): descriptive text that
/// starts with kMat5Text, then version 0x0100 and the endian indicator "IM" (or "MI").
constexpr size_t kMat5HeaderBytes = 128;
constexpr char kMat5Text[] = "MATLAB 5.0 MAT-file";
/// MAT 5 data types of the elements checked below (MATLAB's MAT-file format, table 1-1).
constexpr uint32_t kMiInt32 = 5, kMiMatrix = 14, kMiCompressed = 15;
/// mxSPARSE_CLASS, the one array class refused.
constexpr uint32_t kMxSparse = 5;
/// zlib inflates at most ~1032 bytes per compressed byte; with margin.
constexpr double kMaxInflateRatio = 1100.0;
/// Bytes of a compressed variable inflated to check its header (tags, dimensions, name).
constexpr size_t kInflatedHeaderBytes = 512;

/// Little- or big-endian uint32 at `p` (the file's byte order).
uint32_t U32(const unsigned char* p, bool swap) {
  const uint32_t v = static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
                     static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
  return swap ? (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24) : v;
}

/// The first `max_out` bytes that the zlib stream [in, in + n) inflates to (fewer when it ends
/// or is corrupt; matio then reports the corruption).
std::string InflatePrefix(const unsigned char* in, size_t n, size_t max_out) {
  std::string out(max_out, '\0');
  z_stream z{};
  if (inflateInit(&z) != Z_OK) return {};
  z.next_in = const_cast<unsigned char*>(in);
  z.avail_in = static_cast<uInt>(std::min<size_t>(n, 1u << 30));
  z.next_out = reinterpret_cast<unsigned char*>(&out[0]);
  z.avail_out = static_cast<uInt>(max_out);
  inflate(&z, Z_SYNC_FLUSH);
  out.resize(max_out - z.avail_out);
  inflateEnd(&z);
  return out;
}

/// Checks the header of one miMATRIX element [p, p + avail) at byte `at` of the file (for
/// messages), whose content can really be at most `max_bytes`: the tag, the dimensions and the
/// name must fit, an array cannot have more elements than content bytes, and sparse arrays are
/// refused. matio allocates what these fields claim before reading, so a forged one made it
/// ask for gigabytes.
void CheckMatrixHeader(const std::string& path, size_t at, const unsigned char* p, size_t avail,
                       bool swap, double max_bytes) {
  const auto bad = [&path, at](const std::string& what) {
    throw Error(path + ": corrupt MAT-file variable at byte " + std::to_string(at) + ": " + what);
  };
  if (avail < 8) return;                  // cut short: matio reports it
  if (U32(p, swap) != kMiMatrix) return;  // not a variable matio allocates for
  const double content = U32(p + 4, swap);
  if (content > max_bytes) bad("its size exceeds the file");
  size_t off = 8;
  uint32_t array_class = 0;
  double elements = 1.0;
  // Sub-elements: array flags, dimensions, name (each 8-byte aligned; small ones in 8 bytes).
  for (int sub = 0; sub < 3 && off + 8 <= avail; ++sub) {
    uint32_t type = U32(p + off, swap), bytes = 0;
    size_t data = off + 8, next;
    if (type >> 16 != 0) {  // small data element: size in the upper half, data in 4 bytes
      bytes = type >> 16;
      type &= 0xffffu;
      data = off + 4;
      next = off + 8;
      if (bytes > 4) bad("a small element holds more than 4 bytes");
    } else {
      bytes = U32(p + off + 4, swap);
      if (static_cast<double>(off) + 8.0 + bytes > content + 8.0) {
        bad("an element is larger than the variable");
      }
      next = off + 8 + ((static_cast<size_t>(bytes) + 7) / 8) * 8;
    }
    if (sub == 0 && bytes >= 4 && data + 4 <= avail) array_class = U32(p + data, swap) & 0xffu;
    if (sub == 1) {
      if (type != kMiInt32 || bytes % 4 != 0) bad("the dimensions are not int32");
      for (size_t d = 0; d < bytes / 4 && data + 4 * d + 4 <= avail; ++d) {
        elements *= static_cast<double>(U32(p + data + 4 * d, swap));
      }
    }
    off = next;
  }
  // matio's sparse reader allocates from unchecked fields (fuzz_broad_mat: 3 GB for a 2 KB
  // file); BROAD variables are full matrices.
  if (array_class == kMxSparse) bad("sparse arrays are not read (BROAD variables are full)");
  if (elements > content) bad("its dimensions claim more elements than it holds");
}

/// Checks the structure of a MAT 5 file before matio sees it: the 128-byte header (matio takes
/// anything else for a MAT v4 file and allocated whatever its first bytes claim, gigabytes for
/// a 107-byte input; v7.3 files go to HDF5), and the tags of every top-level variable
/// (CheckMatrixHeader), inflating the first bytes of compressed ones. BROAD trials are MAT 5.
void CheckMat5Structure(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto* b = reinterpret_cast<const unsigned char*>(file.data());
  const size_t n = file.size();
  const bool text = n >= kMat5HeaderBytes && file.compare(0, sizeof(kMat5Text) - 1, kMat5Text) == 0;
  const bool little = n >= kMat5HeaderBytes && b[126] == 'I' && b[127] == 'M';
  const bool big = n >= kMat5HeaderBytes && b[126] == 'M' && b[127] == 'I';
  if (!text || !(little || big)) {
    throw Error(path +
                ": not a MATLAB 5 MAT-file (no 128-byte \"MATLAB 5.0 MAT-file\" header; "
                "BROAD trials are MAT 5 files, v4 and v7.3/HDF5 files are not read)");
  }
  for (size_t off = kMat5HeaderBytes; off + 8 <= n;) {
    const uint32_t type = U32(b + off, big);
    const size_t bytes = U32(b + off + 4, big);
    const size_t left = n - off - 8;
    if (bytes > left) {
      throw Error(path + ": corrupt MAT-file: an element at byte " + std::to_string(off) +
                  " claims " + std::to_string(bytes) + " bytes, " + std::to_string(left) +
                  " remain");
    }
    if (type == kMiCompressed) {
      const std::string head = InflatePrefix(b + off + 8, bytes, kInflatedHeaderBytes);
      CheckMatrixHeader(path, off, reinterpret_cast<const unsigned char*>(head.data()), head.size(),
                        big, kMaxInflateRatio * static_cast<double>(bytes) + 64.0);
      off += 8 + bytes;
    } else {
      CheckMatrixHeader(path, off, b + off, 8 + bytes, big, static_cast<double>(bytes));
      off += 8 + ((bytes + 7) / 8) * 8;
    }
  }
}

MatPtr OpenMat(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": file does not exist");
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) == 0) {
    throw Error(path + ": file is empty (not a MATLAB .mat file)");
  }
  CheckMat5Structure(path);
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
