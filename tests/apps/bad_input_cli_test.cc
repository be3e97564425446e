// Issue 17: bad input files through every subcommand that reads that kind of file. From one
// simulated alignment procedure (imu.csv, mocap.csv, truth.csv, truth.json) the suite writes
// defective variants, each with one defect: IMU CSVs, trajectory CSVs, mocap CSVs, calibration
// JSONs, params JSONs and .mat files. Each command given a defective file must exit non-zero with
// one stderr line "mimu: error: ..." that names the file (and the line where there is one) and
// the defect, and leave none of its output files behind. A few IMU plausibility findings (units,
// a timestamp gap) are checked too, as warnings that refuse under --strict.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/csv.h"
#include "core/signal.h"
#include "tests/apps/run_mimu.h"
#include "tests/test_util.h"

namespace mimu {
namespace {

using testing::CountLines;
using testing::ErrorCase;
using testing::ExpectOneLineErrors;
using testing::ReadText;
using testing::RunMimu;
using testing::RunResult;

using Lines = std::vector<std::string>;

/// The lines of a text file, without their newlines.
Lines ReadLines(const std::string& path) {
  std::ifstream in(path);
  Lines lines;
  std::string s;
  while (std::getline(in, s)) lines.push_back(s);
  return lines;
}

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string s;
  while (std::getline(ss, s, ',')) f.push_back(s);
  if (!line.empty() && line.back() == ',') f.push_back("");
  return f;
}

std::string JoinCommas(const std::vector<std::string>& f) {
  std::string s;
  for (size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}

/// Lines joined, each ended by a newline.
std::string Text(const Lines& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

/// `lines` with field `col` (0-based) of line index `row` (0 = the header) replaced.
Lines SetCell(Lines lines, size_t row, size_t col, const std::string& value) {
  std::vector<std::string> f = SplitCommas(lines.at(row));
  f.at(col) = value;
  lines[row] = JoinCommas(f);
  return lines;
}

/// `lines` without the column named `name`.
Lines DropColumn(Lines lines, const std::string& name) {
  const std::vector<std::string> header = SplitCommas(lines.at(0));
  size_t col = 0;
  while (col < header.size() && header[col] != name) ++col;
  EXPECT_LT(col, header.size()) << name;
  for (std::string& l : lines) {
    std::vector<std::string> f = SplitCommas(l);
    if (col < f.size()) f.erase(f.begin() + static_cast<long>(col));
    l = JoinCommas(f);
  }
  return lines;
}

class BadInputCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(mimu::testing::MakeTempDir("bad_input_cli"));
    const RunResult r =
        RunMimu(*dir_, "simulate --scenario alignment --seed 1 --out-dir '" + *dir_ + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    WriteBadFiles();
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*dir_);
    delete dir_;
  }
  static std::string Path(const std::string& f) { return *dir_ + "/" + f; }
  static std::string P(const std::string& f) { return "'" + Path(f) + "'"; }
  static void Write(const std::string& f, const std::string& text) { WriteText(Path(f), text); }

  static void WriteBadFiles();

  /// Runs each case and checks, besides its one error line, that none of `outputs` exists.
  static void ExpectRefusals(const std::vector<ErrorCase>& cases,
                             const std::vector<std::string>& outputs) {
    for (const ErrorCase& c : cases) {
      for (const std::string& o : outputs) std::filesystem::remove(Path(o));
      ExpectOneLineErrors(*dir_, {c});
      for (const std::string& o : outputs) {
        EXPECT_FALSE(std::filesystem::exists(Path(o))) << c.args << " left " << o;
      }
    }
  }

  /// The commands that read an IMU log, with `imu` as that log; outputs out.*.
  static std::vector<std::string> ImuCommands(const std::string& imu) {
    const std::string cal = " --calibration " + P("truth.json");
    return {
        "filter --method mahony --input " + P(imu) + " --out " + P("out.csv"),
        "smooth --input " + P(imu) + " --out " + P("out.csv") + " --summary " + P("out.json"),
        "calibrate --input " + P(imu) + " --out " + P("out.json"),
        "apply-calibration --input " + P(imu) + cal + " --out " + P("out.csv"),
        "align --imu " + P(imu) + " --mocap " + P("mocap.csv") + cal + " --out " + P("out.json") +
            " --reference " + P("out.csv"),
        "score --estimate " + P("truth.csv") + " --reference " + P("truth.csv") + " --imu " +
            P(imu),
    };
  }

  static std::string* dir_;
};
std::string* BadInputCliTest::dir_ = nullptr;

void BadInputCliTest::WriteBadFiles() {
  const Lines imu = ReadLines(Path("imu.csv"));
  const Lines truth = ReadLines(Path("truth.csv"));
  const Lines mocap = ReadLines(Path("mocap.csv"));
  ASSERT_GT(imu.size(), 100u);
  ASSERT_EQ(imu[0], "t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z");
  ASSERT_GT(truth.size(), 100u);
  ASSERT_EQ(SplitCommas(truth[0]).at(1), "qw");
  ASSERT_GT(mocap.size(), 100u);
  ASSERT_EQ(mocap[0].rfind("t,qw,qx,qy,qz,m0_x,m0_y,m0_z,m1_x", 0), 0u);

  // IMU CSV, one defect each.
  Write("imu_empty.csv", "");
  Write("imu_header_only.csv", imu[0] + "\n");
  Write("imu_no_header.csv", Text(Lines(imu.begin() + 1, imu.end())));
  Write("imu_no_acc_z.csv", Text(DropColumn(imu, "acc_z")));
  Write("imu_no_t.csv", Text(DropColumn(imu, "t")));
  Write("imu_mag_partial.csv", Text(DropColumn(imu, "mag_z")));
  Write("imu_dup_col.csv", Text(SetCell(imu, 0, 5, "acc_x")));
  {
    Lines l = imu;
    l[0] += ",";
    for (size_t i = 1; i < l.size(); ++i) l[i] += ",0";
    Write("imu_empty_colname.csv", Text(l));
  }
  Write("imu_nonnum.csv", Text(SetCell(imu, 4, 2, "abc")));
  {
    Lines l = imu;
    std::vector<std::string> f = SplitCommas(l[6]);
    f.resize(f.size() - 2);
    l[6] = JoinCommas(f);
    Write("imu_short_row.csv", Text(l));
  }
  Write("imu_nan.csv", Text(SetCell(imu, 9, 1, "nan")));
  Write("imu_inf.csv", Text(SetCell(imu, 9, 4, "inf")));
  Write("imu_t_empty.csv", Text(SetCell(imu, 9, 0, "")));
  {
    Lines l = imu;
    std::swap(l[10], l[11]);
    Write("imu_t_back.csv", Text(l));
  }
  Write("imu_t_dup.csv", Text(SetCell(imu, 11, 0, SplitCommas(imu[10])[0])));
  Write("imu_one_sample.csv", Text(Lines(imu.begin(), imu.begin() + 2)));
  {
    Lines l = imu;
    const std::string last = l.back();
    l.pop_back();
    Write("imu_truncated.csv", Text(l) + last.substr(0, last.size() / 2));
  }
  {
    Lines l = imu;
    l.insert(l.begin() + 20, "");
    Write("imu_blank_line.csv", Text(l));
  }

  // Trajectory CSV (truth.csv: t,qw,qx,qy,qz,...).
  Write("traj_not_unit.csv", Text(SetCell(truth, 5, 1, "0.5")));
  Write("traj_partial_quat.csv", Text(SetCell(truth, 5, 2, "")));
  Write("traj_no_qw.csv", Text(DropColumn(truth, "qw")));
  {
    Lines l = truth;
    std::swap(l[10], l[11]);
    Write("traj_t_back.csv", Text(l));
  }
  Write("traj_header_only.csv", truth[0] + "\n");
  {
    // The estimate starts 1000 s after the reference ends: nothing to score.
    Lines l = truth;
    for (size_t i = 1; i < l.size(); ++i) {
      l[i] = SetCell(l, i, 0, std::to_string(1000.0 + 0.01 * static_cast<double>(i)))[i];
    }
    Write("traj_later.csv", Text(l));
  }

  // Mocap CSV (mocap.csv: t,qw,qx,qy,qz,m0_x,...).
  {
    Lines l = mocap;
    std::swap(l[30], l[31]);
    Write("mocap_t_back.csv", Text(l));
  }
  Write("mocap_not_unit.csv", Text(SetCell(mocap, 7, 1, "2")));
  Write("mocap_nonnum.csv", Text(SetCell(mocap, 3, 0, "0.0.1")));
  Write("mocap_header_only.csv", mocap[0] + "\n");
  Write("mocap_marker_hole.csv",
        Text(DropColumn(DropColumn(DropColumn(mocap, "m0_x"), "m0_y"), "m0_z")));
  Write("mocap_marker_inf.csv", Text(SetCell(mocap, 12, 6, "inf")));

  // Calibration JSON.
  Write("cal_not_json.json", "gyroscope: {bias_rad_s: [0, 0, 0]}\n");
  Write("cal_empty.json", "\n");
  Write("cal_array.json", "[1, 2, 3]\n");
  Write("cal_no_section.json", "{\"version\": 1}\n");
  Write("cal_misspelt.json", "{\"gyroscope\": {\"bias\": [0, 0, 0]}}\n");
  Write("cal_wrong_type.json", "{\"gyroscope\": {\"bias_rad_s\": \"0, 0, 0\"}}\n");
  Write("cal_singular.json",
        "{\"magnetometer\": {\"soft_iron\": [[1, 0, 0], [0, 1, 0], [1, 1, 0]]}}\n");
  Write("cal_inf.json",
        "{\"magnetometer\": {\"soft_iron\": [[1e999, 0, 0], [0, 1, 0], [0, 0, 1]]}}\n");
  Write("cal_zero_quat.json", "{\"magnetometer\": {\"rotation_to_imu_wxyz\": [0, 0, 0, 0]}}\n");
  Write("cal_version.json", "{\"version\": 3, \"gyroscope\": {\"bias_rad_s\": [0, 0, 0]}}\n");
  Write("cal_segments_overlap.json",
        "{\"version\": 2, \"magnetometer\": {\"hard_iron_segments\": [{\"t_start_s\": 0, "
        "\"t_end_s\": 10, \"hard_iron\": [1, 2, 3]}, {\"t_start_s\": 5, \"t_end_s\": 20, "
        "\"hard_iron\": [1, 2, 3]}]}}\n");

  // Params JSON: shared defects, and a wrong type and an out-of-range value per command.
  Write("par_unknown.json", "{\"no_such_key\": 1}\n");
  Write("par_array.json", "[]\n");
  Write("par_truncated.json", "{\"max_gap_s\": \n");
  Write("par_smooth_type.json", "{\"noise\": {\"acc_at_sample_time\": 1}}\n");
  Write("par_smooth_range.json", "{\"knot_rate_hz\": 0}\n");
  Write("par_calib_type.json", "{\"static_poses\": {\"edge_trim_s\": \"0.3\"}}\n");
  Write("par_filter_type.json", "{\"kp\": \"high\"}\n");
  Write("par_filter_range.json", "{\"kp\": -1}\n");
  Write("par_calib_range.json", "{\"magnetometer\": {\"min_samples\": 5}}\n");
  Write("par_align_type.json", "{\"max_gap_s\": [1]}\n");
  Write("par_align_range.json", "{\"body\": {\"min_correlation\": 1.5}}\n");

  // .mat files that are not MATLAB files.
  Write("text.mat", "t,gyr_x\n0,1\n");
  Write("empty.mat", "");

  // Plausibility findings: readable logs in wrong units or with a gap.
  ImuLog log = io::ReadImuCsv(Path("imu.csv"));
  ImuLog g = log;
  g.acc /= 9.81;
  io::WriteImuCsv(Path("imu_acc_g.csv"), g);
  ImuLog gauss = log;
  gauss.mag /= 100.0;
  io::WriteImuCsv(Path("imu_mag_gauss.csv"), gauss);
  ImuLog gap = log;
  gap.t.tail(gap.size() / 2).array() += 5.0;
  io::WriteImuCsv(Path("imu_gap.csv"), gap);
  // Without their last line end (a cut inside the last number, csv_test, leaves them so too).
  for (const char* f : {"imu", "truth", "mocap"}) {
    std::ifstream whole(Path(std::string(f) + ".csv"));
    const std::string t((std::istreambuf_iterator<char>(whole)), std::istreambuf_iterator<char>());
    Write(std::string(f) + "_cut.csv", t.substr(0, t.size() - 1));
  }
}

TEST_F(BadInputCliTest, ImuCsvRefusedByEveryCommandThatReadsIt) {
  // The expected text names the file and, where the defect sits on one line, PATH:LINE[:FIELD].
  const std::vector<std::pair<std::string, std::string>> defects = {
      {"imu_empty.csv", "imu_empty.csv: file is empty"},
      {"imu_header_only.csv", "imu_header_only.csv: no data rows after the header"},
      {"imu_no_header.csv", "imu_no_header.csv:1:1: missing header row"},
      {"imu_no_acc_z.csv", "imu_no_acc_z.csv: missing required column 'acc_z'"},
      {"imu_no_t.csv", "imu_no_t.csv: missing required column 't'"},
      {"imu_mag_partial.csv", "imu_mag_partial.csv: missing required column 'mag_z'"},
      {"imu_dup_col.csv", "imu_dup_col.csv:1:6: duplicate column name 'acc_x' (also column 5)"},
      {"imu_empty_colname.csv", "imu_empty_colname.csv:1:11: empty column name in header"},
      {"imu_nonnum.csv", "imu_nonnum.csv:5:3: field 'gyr_y' is not a number: 'abc'"},
      {"imu_short_row.csv", "imu_short_row.csv:7: wrong field count: 8, expected 10"},
      {"imu_nan.csv", "imu_nan.csv:10:2: 'gyr_x' is not finite"},
      {"imu_inf.csv", "imu_inf.csv:10:5: 'acc_x' is not finite"},
      {"imu_t_empty.csv", "imu_t_empty.csv:10:1: timestamp 't' is not finite"},
      {"imu_t_back.csv",
       "imu_t_back.csv:12:1: timestamp 0.09 is before the previous one 0.1 (line 11)"},
      {"imu_t_dup.csv",
       "imu_t_dup.csv:12:1: timestamp 0.09 duplicates the previous one 0.09 (line 11)"},
      {"imu_truncated.csv", "imu_truncated.csv:3702: wrong field count: 6, expected 10"},
      {"imu_blank_line.csv", "imu_blank_line.csv:21: blank line inside the data"},
  };
  for (const auto& [file, expect] : defects) {
    SCOPED_TRACE(file);
    std::vector<ErrorCase> cases;
    for (const std::string& c : ImuCommands(file)) cases.push_back({c, expect});
    ExpectRefusals(cases, {"out.csv", "out.json"});
  }
}

TEST_F(BadInputCliTest, SingleSampleImuLogRefusedByTheCommandsThatNeedMore) {
  // One sample is a valid log for apply-calibration (not tested here); the estimators refuse
  // it, though their messages name the stage rather than the file.
  const std::vector<std::string> c = ImuCommands("imu_one_sample.csv");
  ExpectRefusals(
      {
          {c[0], "filter 'mahony': log has fewer than 2 samples"},
          {c[1], "smoother input: needs at least 10 samples, got 1"},
          {c[4], "alignment: the IMU log has fewer than 3 samples"},
          {c[5], "imu_one_sample.csv: --imu must be on the estimate's timestamps (1 samples vs"},
      },
      {"out.csv", "out.json"});
}

TEST_F(BadInputCliTest, TrajectoryCsvRefusedAsEstimateAndAsReference) {
  const std::vector<std::pair<std::string, std::string>> defects = {
      {"traj_not_unit.csv", "traj_not_unit.csv:6:2: quaternion is not unit"},
      {"traj_partial_quat.csv", "traj_partial_quat.csv:6:2: quaternion is partly empty/NaN"},
      {"traj_no_qw.csv", "traj_no_qw.csv: missing required column 'qw'"},
      {"traj_t_back.csv", "traj_t_back.csv:12:1: timestamp 0.09 is before the previous one 0.1"},
      {"traj_header_only.csv", "traj_header_only.csv: no data rows after the header"},
  };
  std::vector<ErrorCase> cases;
  for (const auto& [file, expect] : defects) {
    cases.push_back({"score --estimate " + P(file) + " --reference " + P("truth.csv"), expect});
    cases.push_back({"score --estimate " + P("truth.csv") + " --reference " + P(file), expect});
  }
  // An estimate entirely after the reference has nothing to be scored against.
  cases.push_back({"score --estimate " + P("traj_later.csv") + " --reference " + P("truth.csv"),
                   "no sample could be scored"});
  ExpectOneLineErrors(*dir_, cases);
}

TEST_F(BadInputCliTest, MocapCsvRefusedByAlign) {
  const std::vector<std::pair<std::string, std::string>> defects = {
      {"mocap_t_back.csv", "mocap_t_back.csv:32:1: timestamp 0.24166666666666667 is before"},
      {"mocap_not_unit.csv", "mocap_not_unit.csv:8:2: quaternion is not unit"},
      {"mocap_nonnum.csv", "mocap_nonnum.csv:4:1: field 't' is not a number: '0.0.1'"},
      {"mocap_header_only.csv", "mocap_header_only.csv: no data rows after the header"},
      {"mocap_marker_hole.csv",
       "mocap_marker_hole.csv: missing required column 'm0_x' (markers must be m0..m3"},
      {"mocap_marker_inf.csv", "mocap_marker_inf.csv:13:7: 'm0_y' is infinite"},
  };
  std::vector<ErrorCase> cases;
  for (const auto& [file, expect] : defects) {
    cases.push_back({"align --imu " + P("imu.csv") + " --mocap " + P(file) + " --calibration " +
                         P("truth.json") + " --out " + P("out.json") + " --reference " +
                         P("out.csv"),
                     expect});
  }
  ExpectRefusals(cases, {"out.csv", "out.json"});
}

TEST_F(BadInputCliTest, CalibrationJsonRefusedByEveryCommandThatReadsIt) {
  const std::vector<std::pair<std::string, std::string>> defects = {
      {"cal_not_json.json", "cal_not_json.json:1:1: invalid JSON"},
      {"cal_empty.json", "cal_empty.json: file is empty"},
      {"cal_array.json", "cal_array.json: expected a JSON object"},
      {"cal_no_section.json", "cal_no_section.json: not a calibration"},
      {"cal_misspelt.json", "cal_misspelt.json: key 'gyroscope': none of its known keys"},
      {"cal_wrong_type.json",
       "cal_wrong_type.json: gyroscope: key 'bias_rad_s': expected an array of 3 numbers"},
      {"cal_singular.json", "cal_singular.json: magnetometer: key 'soft_iron': matrix is singular"},
      {"cal_inf.json",
       "cal_inf.json: invalid JSON: [json.exception.out_of_range.406] number "
       "overflow parsing '1e999'"},
      {"cal_zero_quat.json",
       "cal_zero_quat.json: magnetometer: key 'rotation_to_imu_wxyz': quaternion [w, x, y, z] "
       "has zero or non-finite norm"},
      {"cal_version.json", "cal_version.json: key 'version': format version 3 is newer"},
      {"cal_segments_overlap.json",
       "cal_segments_overlap.json: magnetometer: key 'hard_iron_segments': segment 1: t_start_s 5 "
       "is not after the previous segment's t_end_s 10"},
  };
  for (const auto& [file, expect] : defects) {
    SCOPED_TRACE(file);
    const std::string cal = " --calibration " + P(file);
    ExpectRefusals(
        {
            {"smooth --input " + P("imu.csv") + cal + " --out " + P("out.csv") + " --summary " +
                 P("out.json"),
             expect},
            {"filter --method mahony --input " + P("imu.csv") + cal + " --out " + P("out.csv"),
             expect},
            {"apply-calibration --input " + P("imu.csv") + cal + " --out " + P("out.csv"), expect},
            {"align --imu " + P("imu.csv") + " --mocap " + P("mocap.csv") + cal + " --out " +
                 P("out.json") + " --reference " + P("out.csv"),
             expect},
        },
        {"out.csv", "out.json"});
  }
}

TEST_F(BadInputCliTest, ParamsJsonRefusedByEveryCommandThatReadsIt) {
  const std::string smooth = "smooth --input " + P("imu.csv") + " --out " + P("out.csv") +
                             " --summary " + P("out.json") + " --params ";
  const std::string filter =
      "filter --method mahony --input " + P("imu.csv") + " --out " + P("out.csv") + " --params ";
  const std::string calibrate =
      "calibrate --input " + P("imu.csv") + " --out " + P("out.json") + " --params ";
  const std::string align = "align --imu " + P("imu.csv") + " --mocap " + P("mocap.csv") +
                            " --out " + P("out.json") + " --reference " + P("out.csv") +
                            " --params ";
  // Each command with the label its params reader puts after the file name.
  const std::vector<std::pair<std::string, std::string>> commands = {
      {smooth, "smoother params"},
      {filter, "filter 'mahony' params"},
      {calibrate, "calibrate params"},
      {align, "align params"},
  };
  std::vector<ErrorCase> cases;
  for (const auto& [c, label] : commands) {
    cases.push_back(
        {c + P("par_unknown.json"), "par_unknown.json: " + label + ": unknown key 'no_such_key'"});
    cases.push_back({c + P("par_truncated.json"),
                     "par_truncated.json:2:1: invalid JSON: [json.exception.parse_error.101] parse "
                     "error at line 2, column 1: syntax error while parsing value - unexpected end "
                     "of input"});
  }
  // filter checks the object itself, the others in the params reader.
  cases.push_back(
      {smooth + P("par_array.json"), "par_array.json: smoother params: must be a JSON object"});
  cases.push_back(
      {filter + P("par_array.json"), "par_array.json: filter params must be a JSON object"});
  cases.push_back(
      {calibrate + P("par_array.json"), "par_array.json: calibrate params: must be a JSON object"});
  cases.push_back(
      {align + P("par_array.json"), "par_array.json: align params: must be a JSON object"});
  cases.push_back({smooth + P("par_smooth_type.json"),
                   "par_smooth_type.json: smoother params.noise: key 'acc_at_sample_time' must be "
                   "true or false"});
  cases.push_back({smooth + P("par_smooth_range.json"),
                   "par_smooth_range.json: smoother params: key 'knot_rate_hz' must be a positive "
                   "number, got 0"});
  cases.push_back({filter + P("par_filter_type.json"),
                   "par_filter_type.json: filter 'mahony' params: key 'kp' must be a number"});
  cases.push_back({filter + P("par_filter_range.json"),
                   "par_filter_range.json: filter 'mahony' params: key 'kp' must be a number >= "
                   "0, got -1"});
  cases.push_back({calibrate + P("par_calib_type.json"),
                   "par_calib_type.json: calibrate params.static_poses: key 'edge_trim_s' must be "
                   "a number"});
  cases.push_back({calibrate + P("par_calib_range.json"),
                   "par_calib_range.json: calibrate params.magnetometer: key 'min_samples' must "
                   "be an integer >= 20, got 5"});
  cases.push_back({align + P("par_align_type.json"),
                   "par_align_type.json: align params: key 'max_gap_s' must be a number"});
  cases.push_back({align + P("par_align_range.json"),
                   "par_align_range.json: align params.body: key 'min_correlation' must be in "
                   "[0, 1], got 1.5"});
  ExpectRefusals(cases, {"out.csv", "out.json"});
}

TEST_F(BadInputCliTest, MatFilesRefusedByConvert) {
  ExpectRefusals(
      {
          {"convert --input " + P("text.mat") + " --out-dir " + P("conv"),
           "text.mat: not a MATLAB 5 MAT-file"},
          {"convert --input " + P("empty.mat") + " --out-dir " + P("conv"),
           "empty.mat: file is empty (not a MATLAB .mat file)"},
          {"convert --input " + P("imu.csv") + " --out-dir " + P("conv"),
           "convert expects a BROAD .mat file"},
      },
      {"conv/imu.csv", "conv/reference.csv"});
}

TEST_F(BadInputCliTest, PlausibilityFindingsRefusedUnderStrict) {
  // The evidence in the message: the median norm of the written log, to 3 digits.
  const ImuLog gauss = io::ReadImuCsv(Path("imu_mag_gauss.csv"));
  std::vector<double> norms(gauss.size());
  for (int k = 0; k < gauss.size(); ++k) norms[k] = gauss.mag.row(k).norm();
  std::ostringstream median;
  median.precision(3);
  median << Median(norms);
  const std::vector<std::pair<std::string, std::string>> defects = {
      {"imu_acc_g.csv",
       "the accelerometer's median norm is 1.01, gravity in g: the toolkit expects m/s²"},
      {"imu_mag_gauss.csv", "the magnetometer's median norm is " + median.str() +
                                ", the earth's field in gauss (multiply by 100)"},
      {"imu_gap.csv", "1 timestamp gap(s) longer than"},
      {"imu_cut.csv",
       "the last line (row " + std::to_string(gauss.size()) + ") does not end with a newline"},
  };
  for (const auto& [file, expect] : defects) {
    SCOPED_TRACE(file);
    const std::string finding = Path(file) + ": " + expect;
    const std::string smooth =
        "smooth --input " + P(file) + " --out " + P("out.csv") + " --summary " + P("out.json");
    const std::string apply = "apply-calibration --input " + P(file) + " --calibration " +
                              P("truth.json") + " --out " + P("out.csv");
    ExpectRefusals({{smooth + " --strict", finding}, {apply + " --strict", finding}},
                   {"out.csv", "out.json"});
    // Without --strict the same finding is a warning and the command runs.
    std::filesystem::remove(Path("out.csv"));
    const RunResult r = RunMimu(*dir_, apply);
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: " + finding), std::string::npos) << r.err;
    EXPECT_TRUE(std::filesystem::exists(Path("out.csv")));
  }
}

TEST_F(BadInputCliTest, CutShortTrajectoryAndMocapCsvsWarnOrRefuseUnderStrict) {
  // A reference or mocap CSV without its last line end (as a cut inside its last number
  // would leave it) still parses; only the missing line end tells.
  const std::string traj_finding =
      Path("truth_cut.csv") + ": the last line (row " +
      std::to_string(io::ReadTrajectoryCsv(Path("truth_cut.csv")).size()) +
      ") does not end with a newline";
  const std::string mocap_finding = Path("mocap_cut.csv") + ": the last line (row " +
                                    std::to_string(io::ReadMocapCsv(Path("mocap_cut.csv")).size()) +
                                    ") does not end with a newline";
  const std::string score =
      "score --estimate " + P("truth.csv") + " --reference " + P("truth_cut.csv");
  const std::string align = "align --imu " + P("imu.csv") + " --mocap " + P("mocap_cut.csv") +
                            " --calibration " + P("truth.json") + " --out " + P("out.json");
  const std::string report = "report --trajectory " + P("truth_cut.csv") + " --imu " +
                             P("imu.csv") + " --out " + P("out.html");
  ExpectRefusals({{score + " --strict", traj_finding},
                  {align + " --strict", mocap_finding},
                  {report + " --strict", traj_finding}},
                 {"out.json", "out.html"});
  for (const std::string& command : {score, report}) {
    const RunResult r = RunMimu(*dir_, command);
    EXPECT_EQ(r.code, 0) << command << "\n" << r.err;
    EXPECT_NE(r.err.find("warning: " + traj_finding), std::string::npos) << r.err;
  }
  EXPECT_TRUE(std::filesystem::exists(Path("out.html")));
}

}  // namespace
}  // namespace mimu
