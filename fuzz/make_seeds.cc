// Writes the fuzzers' generated seeds into <dir>/<target>/: small BROAD-like .mat files (plain
// and zlib-compressed, as BROAD stores them), the params JSON of every reader from its
// defaults, a calibration and an alignment JSON, and a mocap CSV. The CSV seeds cut from data/
// are added by fuzz/CMakeLists.txt. Generated from the code so they follow its formats.
#include <matio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/alignment.h"
#include "calib/calibrate.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "core/params_json.h"
#include "eval/filter_config.h"
#include "filters/filter.h"
#include "smoother/smoother.h"

namespace {

namespace io = mimu::io;

/// Samples per generated log: enough rows to pass the readers, few enough bytes to mutate fast.
constexpr int kSeedSamples = 12;

void WriteVar(mat_t* mat, const char* name, Eigen::MatrixXd m, matio_compression compression) {
  size_t dims[2] = {static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols())};
  matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, m.data(), 0);
  Mat_VarWrite(mat, var, compression);
  Mat_VarFree(var);
}

/// A BROAD trial of kSeedSamples at 100 Hz: rotation about z, valid optical reference.
bool WriteBroadMat(const std::string& path, matio_compression compression) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  if (mat == nullptr) return false;
  const int n = kSeedSamples;
  Eigen::MatrixXd gyr = Eigen::MatrixXd::Zero(n, 3), acc = Eigen::MatrixXd::Zero(n, 3), mag(n, 3),
                  quat(n, 4);
  gyr.col(2).setConstant(0.5);
  acc.col(2).setConstant(9.81);
  std::vector<uint8_t> movement(n, 1);
  for (int i = 0; i < n; ++i) {
    const double half = 0.5 * 0.5 * i / 100.0;
    quat.row(i) << std::cos(half), 0.0, 0.0, std::sin(half);
    mag.row(i) << 20.0 * std::cos(2 * half), 20.0 * std::sin(2 * half), -40.0;
  }
  WriteVar(mat, "imu_gyr", gyr, compression);
  WriteVar(mat, "imu_acc", acc, compression);
  WriteVar(mat, "imu_mag", mag, compression);
  WriteVar(mat, "opt_quat", quat, compression);
  WriteVar(mat, "opt_pos", Eigen::MatrixXd::Zero(n, 3), compression);
  WriteVar(mat, "sampling_rate", Eigen::MatrixXd::Constant(1, 1, 100.0), compression);
  size_t dims[2] = {movement.size(), 1};
  matvar_t* var = Mat_VarCreate("movement", MAT_C_UINT8, MAT_T_UINT8, 2, dims, movement.data(), 0);
  Mat_VarWrite(mat, var, compression);
  Mat_VarFree(var);
  Mat_Close(mat);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <seed dir>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* t :
       {"broad_mat", "params_json", "calibration_json", "alignment_json", "mocap_csv"}) {
    std::filesystem::create_directories(dir + "/" + t);
  }
  if (!WriteBroadMat(dir + "/broad_mat/plain.mat", MAT_COMPRESSION_NONE) ||
      !WriteBroadMat(dir + "/broad_mat/zlib.mat", MAT_COMPRESSION_ZLIB)) {
    std::fprintf(stderr, "make_seeds: cannot write the .mat seeds in %s\n", dir.c_str());
    return 1;
  }
  const std::string p = dir + "/params_json/";
  io::WriteJsonFile(p + "smoother.json", io::WriteParams(mimu::smoother::SmootherParams()));
  io::WriteJsonFile(p + "calibrate.json", io::WriteParams(mimu::calib::CalibrateParams()));
  io::WriteJsonFile(p + "align.json", io::WriteParams(mimu::calib::AlignmentParams()));
  for (const mimu::filters::FilterMethod m : mimu::filters::FilterMethods()) {
    const std::string name = mimu::filters::FilterMethodName(m);
    io::WriteJsonFile(p + "filter_" + name + ".json",
                      mimu::eval::FilterConfigToJson(mimu::eval::FilterConfigFromJson(name, {})));
  }
  io::WriteJsonFile(p + "preset.json", io::Json{{"preset", "broad"}});

  mimu::Calibration c;
  c.gyr_bias << 0.01, -0.02, 0.003;
  c.acc_scale(0, 1) = 0.01;
  c.mag_hard_iron << 5.0, -3.0, 12.0;
  c.mag_soft_iron(1, 1) = 1.05;
  c.q_imu_mag = mimu::Quat(0.9, 0.1, 0.0, 0.1).normalized();
  c.field_magnitude = 48.0;
  c.dip_deg = 60.0;
  io::WriteJsonFile(dir + "/calibration_json/full.json", io::ToJson(c));
  io::WriteJsonFile(dir + "/calibration_json/gyro_only.json",
                    io::Json{{"gyroscope", {{"bias_rad_s", {0.1, 0.2, 0.3}}}}});

  mimu::Alignment a;
  a.q_imu_marker = mimu::Quat(0.7, 0.7, 0.1, 0.0).normalized();
  a.q_earth_mocap = mimu::Quat(0.0, 0.0, 0.0, 1.0);  // a half turn: w = 0
  a.time_offset_s = -2.5;
  a.clock_drift_ppm = 30.0;
  io::Json nested = io::ToJson(a);
  io::WriteJsonFile(dir + "/alignment_json/nested.json", nested);
  io::WriteJsonFile(dir + "/alignment_json/top_level.json",
                    nested.contains("alignment") ? nested["alignment"] : nested);

  mimu::MocapLog mocap;
  mocap.t = mimu::VecX::LinSpaced(kSeedSamples, 1.0, 1.0 + (kSeedSamples - 1) / 120.0);
  mocap.q_wxyz = mimu::MatX4::Zero(kSeedSamples, 4);
  mocap.q_wxyz.col(0).setOnes();
  mocap.q_wxyz.row(3).setConstant(std::nan(""));  // a lost frame
  mocap.markers = Eigen::MatrixXd::Random(kSeedSamples, 9);
  mocap.markers(5, 4) = std::nan("");
  io::WriteMocapCsv(dir + "/mocap_csv/markers_and_quat.csv", mocap);
  mocap.q_wxyz.resize(0, 4);
  io::WriteMocapCsv(dir + "/mocap_csv/markers_only.csv", mocap);
  return 0;
}
