#include "core/io/json_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "tests/core/expect_error.h"
#include "tests/test_util.h"

namespace mimu::io {
namespace {

using mimu::testing::ExpectErrorContains;

Calibration SampleCalibration() {
  Calibration c;
  c.gyr_bias = Vec3(0.01, -0.02, 0.003);
  c.gyr_scale << 1.01, 0.001, 0, 0.002, 0.99, 0, 0, 0.003, 1.0;
  c.acc_bias = Vec3(0.1, 0.2, -0.3);
  c.acc_scale = Mat3::Identity() * 1.02;
  c.mag_hard_iron = Vec3(12.5, -3.25, 40.0);
  c.mag_soft_iron << 1.1, 0.05, 0.01, 0.05, 0.9, 0.02, 0.01, 0.02, 1.0;
  c.q_imu_mag = QuatExp(Vec3(0.1, -0.2, 0.3));
  c.field_magnitude = 49.8;
  c.dip_deg = 67.5;
  return c;
}

TEST(JsonIoTest, CalibrationRoundTripThroughFile) {
  const Calibration c = SampleCalibration();
  const std::string dir = mimu::testing::MakeTempDir("json");
  const std::string path = dir + "/calib.json";
  WriteJsonFile(path, ToJson(c));
  const Calibration back = CalibrationFromJson(ReadJsonFile(path), path);
  EXPECT_EQ(back.gyr_bias, c.gyr_bias);
  EXPECT_EQ(back.gyr_scale, c.gyr_scale);
  EXPECT_EQ(back.acc_bias, c.acc_bias);
  EXPECT_EQ(back.acc_scale, c.acc_scale);
  EXPECT_EQ(back.mag_hard_iron, c.mag_hard_iron);
  EXPECT_EQ(back.mag_soft_iron, c.mag_soft_iron);
  EXPECT_NEAR(AngleBetween(back.q_imu_mag, c.q_imu_mag), 0.0, 1e-15);
  EXPECT_EQ(back.field_magnitude, c.field_magnitude);
  EXPECT_EQ(back.dip_deg, c.dip_deg);
  std::filesystem::remove_all(dir);
}

TEST(JsonIoTest, CalibrationKeysAreTheDocumentedOnes) {
  const Json j = ToJson(SampleCalibration());
  EXPECT_EQ(j["gyroscope"]["bias_rad_s"][1].get<double>(), -0.02);
  EXPECT_EQ(j["gyroscope"]["scale"][0][1].get<double>(), 0.001);  // row 0, column 1
  EXPECT_EQ(j["accelerometer"]["bias"][2].get<double>(), -0.3);
  EXPECT_EQ(j["magnetometer"]["hard_iron"][0].get<double>(), 12.5);
  EXPECT_EQ(j["magnetometer"]["soft_iron"][1][2].get<double>(), 0.02);
  EXPECT_EQ(j["magnetometer"]["dip_deg"].get<double>(), 67.5);
  // Quaternion in file order [w, x, y, z].
  const Quat q = SampleCalibration().q_imu_mag;
  EXPECT_EQ(j["magnetometer"]["rotation_to_imu_wxyz"][0].get<double>(), q.w());
  EXPECT_EQ(j["magnetometer"]["rotation_to_imu_wxyz"][3].get<double>(), q.z());
}

TEST(JsonIoTest, MissingSectionsKeepDefaults) {
  const Calibration c =
      CalibrationFromJson(Json::parse(R"({"gyroscope": {"bias_rad_s": [1, 2, 3]}})"), "x");
  EXPECT_EQ(c.gyr_bias, Vec3(1, 2, 3));
  EXPECT_EQ(c.gyr_scale, Mat3::Identity());
  EXPECT_EQ(c.mag_soft_iron, Mat3::Identity());
  EXPECT_EQ(c.field_magnitude, 0.0);
}

TEST(JsonIoTest, AlignmentRoundTripAndNormalisation) {
  Alignment a;
  a.q_imu_marker = QuatExp(Vec3(0.3, 0.0, -0.1));
  a.q_earth_mocap = QuatFromYaw(1.2);
  a.time_offset_s = -0.0125;
  a.clock_drift_ppm = 35.0;
  const Alignment back = AlignmentFromJson(ToJson(a), "mem");
  EXPECT_NEAR(AngleBetween(back.q_imu_marker, a.q_imu_marker), 0.0, 1e-15);
  EXPECT_NEAR(AngleBetween(back.q_earth_mocap, a.q_earth_mocap), 0.0, 1e-15);
  EXPECT_EQ(back.time_offset_s, a.time_offset_s);
  EXPECT_EQ(back.clock_drift_ppm, a.clock_drift_ppm);
  // [w, x, y, z] = [2, 0, 0, 0] normalises to identity; [0, 0, 0, 2] to 180° about z.
  const Alignment n = AlignmentFromJson(
      Json::parse(
          R"({"alignment": {"q_imu_marker_wxyz": [2, 0, 0, 0], "q_earth_mocap_wxyz": [0, 0, 0, 2]}})"),
      "mem");
  EXPECT_EQ(n.q_imu_marker.w(), 1.0);
  EXPECT_EQ(n.q_earth_mocap.z(), 1.0);
}

TEST(JsonIoTest, ErrorsNameSourceAndKey) {
  ExpectErrorContains(
      [] {
        CalibrationFromJson(Json::parse(R"({"gyroscope": {"bias_rad_s": [1, 2]}})"), "cal.json");
      },
      {"cal.json", "gyroscope", "'bias_rad_s'", "3 numbers"});
  ExpectErrorContains(
      [] {
        CalibrationFromJson(Json::parse(R"({"accelerometer": {"scale": [[1,0,0],[0,1,0]]}})"),
                            "cal.json");
      },
      {"cal.json", "accelerometer", "'scale'", "3 x 3"});
  ExpectErrorContains(
      [] {
        CalibrationFromJson(Json::parse(R"({"magnetometer": {"dip_deg": "high"}})"), "cal.json");
      },
      {"cal.json", "'dip_deg'", "number"});
  ExpectErrorContains(
      [] { CalibrationFromJson(Json::parse(R"({"magnetometer": 3})"), "cal.json"); },
      {"cal.json", "'magnetometer'", "object"});
  // A calibration that would change nothing: no section, or only unknown (misspelt) keys.
  ExpectErrorContains(
      [] { CalibrationFromJson(Json::parse(R"({"gyr_bias": [1, 2, 3]})"), "cal.json"); },
      {"cal.json", "not a calibration", "'gyroscope'"});
  ExpectErrorContains(
      [] { CalibrationFromJson(Json::parse(R"({"gyroscope": {"bias": [1, 2, 3]}})"), "cal.json"); },
      {"cal.json", "'gyroscope'", "'bias_rad_s'"});
  ExpectErrorContains(
      [] { CalibrationFromJson(Json::parse(R"({"magnetometer": {}})"), "cal.json"); },
      {"cal.json", "'magnetometer'", "'hard_iron'"});
  ExpectErrorContains([] { AlignmentFromJson(Json::parse(R"({})"), "al.json"); },
                      {"al.json", "'alignment'"});
  ExpectErrorContains(
      [] {
        AlignmentFromJson(Json::parse(R"({"alignment": {"q_imu_marker_wxyz": [0,0,0,0]}})"),
                          "al.json");
      },
      {"al.json", "'q_imu_marker_wxyz'", "norm"});
  int i = 0;
  ExpectErrorContains([&] { JsonGet(Json::parse(R"({"iters": 2.5})"), "iters", &i, "params"); },
                      {"params", "'iters'", "integer"});
  bool b = false;
  ExpectErrorContains([&] { JsonGet(Json::parse(R"({"on": 1})"), "on", &b, "params"); },
                      {"params", "'on'", "true or false"});
}

TEST(JsonIoTest, NewerOrBadFormatVersionsAreErrors) {
  // calib.json carries "version": 1, or 2 with hard-iron segments; alignment.json 1; a newer
  // format must not be misread.
  const Json cal = {{"version", 1}, {"gyroscope", {{"bias_rad_s", {0.1, 0.2, 0.3}}}}};
  EXPECT_NEAR(CalibrationFromJson(cal, "c.json").gyr_bias.y(), 0.2, 0.0);
  Json newer = cal;
  newer["version"] = 3;
  testing::ExpectErrorContains([&] { CalibrationFromJson(newer, "c.json"); },
                               {"c.json", "version", "newer"});
  Json bad = cal;
  bad["version"] = "one";
  testing::ExpectErrorContains([&] { CalibrationFromJson(bad, "c.json"); },
                               {"c.json", "version", "positive integer"});
  Json al = ToJson(Alignment())["alignment"];
  al["version"] = 3;
  testing::ExpectErrorContains([&] { AlignmentFromJson(al, "a.json"); }, {"a.json", "newer"});
}

TEST(JsonIoTest, FileErrorsNamePathAndPosition) {
  const std::string dir = mimu::testing::MakeTempDir("json_bad");
  ExpectErrorContains([&] { ReadJsonFile(dir + "/none.json"); }, {"none.json", "does not exist"});
  const std::string empty = dir + "/empty.json";
  std::ofstream(empty) << "  \n";
  ExpectErrorContains([&] { ReadJsonFile(empty); }, {"empty.json", "empty"});
  const std::string bad = dir + "/bad.json";
  std::ofstream(bad) << "{\n  \"a\": 1,\n  \"b\": ]\n}\n";
  ExpectErrorContains([&] { ReadJsonFile(bad); }, {"bad.json:3:", "invalid JSON"});
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mimu::io
