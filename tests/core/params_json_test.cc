#include "core/params_json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/core/expect_error.h"

namespace mimu::io {
namespace {

using mimu::testing::ExpectErrorContains;

enum class Mode { kOff, kFull, kHeading };

const Choices<Mode>& ModeChoices() {
  static const Choices<Mode> kChoices = {
      {"off", Mode::kOff}, {"full", Mode::kFull}, {"heading", Mode::kHeading}};
  return kChoices;
}

struct Inner {
  double gain = 0.5;
  int count = 3;

  template <class V>
  void Visit(V& v) {
    v("gain", &gain, io::AtLeast(0.0));
    v("count", &count);
  }
};

/// One field of every supported kind, with non-zero defaults.
struct Outer {
  double rate_hz = 100.0;
  bool enabled = true;
  std::string name = "paper";
  Vec3 offset = Vec3(1.0, 2.0, 3.0);
  Mat3 scale = Mat3::Identity();
  std::optional<double> bias;
  std::optional<Vec3> lever;
  std::optional<Mat3> distortion;
  std::optional<Quat> rotation;
  Mode mode = Mode::kHeading;
  Inner inner;

  template <class V>
  void Visit(V& v) {
    v("rate_hz", &rate_hz);
    v("enabled", &enabled);
    v("name", &name);
    v("offset", &offset);
    v("scale", &scale);
    v("bias", &bias);
    v("lever", &lever);
    v("distortion", &distortion);
    v("rotation_wxyz", &rotation);
    v.OneOf("mode", ModeChoices(), &mode);
    v.Section("inner", &inner);
  }
};

Outer Read(const Json& j) {
  Outer p;
  ReadParams(j, "params", &p);
  return p;
}

TEST(ParamsJsonTest, AbsentKeysKeepTheDefaultsAndNullReadsAsEmpty) {
  for (const Json& j : {Json(), Json::object()}) {
    const Outer p = Read(j);
    EXPECT_EQ(p.rate_hz, 100.0);
    EXPECT_EQ(p.name, "paper");
    EXPECT_EQ(p.offset, Vec3(1.0, 2.0, 3.0));
    EXPECT_FALSE(p.bias.has_value());
    EXPECT_EQ(p.mode, Mode::kHeading);
    EXPECT_EQ(p.inner.count, 3);
  }
}

TEST(ParamsJsonTest, ReadsEveryKind) {
  const Outer p = Read(Json::parse(R"({
      "rate_hz": 50, "enabled": false, "name": "broad", "offset": [4, 5, 6],
      "scale": [[2, 0, 0], [0, 3, 0], [0, 0, 4]], "bias": 0.25, "lever": [0.1, 0.2, 0.3],
      "distortion": [[1, 0.5, 0], [0.5, 1, 0], [0, 0, 1]], "rotation_wxyz": [2, 0, 0, 0],
      "mode": "full", "inner": {"gain": 2.5, "count": 7}})"));
  EXPECT_EQ(p.rate_hz, 50.0);  // an integer where a number is expected is fine
  EXPECT_FALSE(p.enabled);
  EXPECT_EQ(p.name, "broad");
  EXPECT_EQ(p.offset, Vec3(4.0, 5.0, 6.0));
  EXPECT_EQ(p.scale, Vec3(2.0, 3.0, 4.0).asDiagonal().toDenseMatrix());
  ASSERT_TRUE(p.bias && p.lever && p.distortion && p.rotation);
  EXPECT_EQ(*p.bias, 0.25);
  EXPECT_EQ(*p.lever, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ((*p.distortion)(0, 1), 0.5);
  // [w, x, y, z] = [2, 0, 0, 0] normalised: the identity.
  EXPECT_EQ(p.rotation->coeffs(), Quat::Identity().coeffs());
  EXPECT_EQ(p.mode, Mode::kFull);
  EXPECT_EQ(p.inner.gain, 2.5);
  EXPECT_EQ(p.inner.count, 7);
}

TEST(ParamsJsonTest, NullClearsOptionalFields) {
  Outer p;
  p.bias = 1.0;
  p.rotation = Quat::Identity();
  ReadParams(Json::parse(R"({"bias": null, "rotation_wxyz": null})"), "params", &p);
  EXPECT_FALSE(p.bias.has_value());
  EXPECT_FALSE(p.rotation.has_value());
}

TEST(ParamsJsonTest, ErrorsNameTheKeyPathAndTheExpectedType) {
  struct Case {
    const char* json;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {R"({"rate_hz": "fast"})", {"params: key 'rate_hz' must be a number"}},
      {R"({"enabled": 1})", {"params: key 'enabled' must be true or false"}},
      {R"({"name": 3})", {"params: key 'name' must be a string"}},
      {R"({"offset": [1, 2]})", {"params: key 'offset' must be an array of 3 numbers"}},
      {R"({"offset": [1, 2, "x"]})", {"params: key 'offset' must be a number"}},
      {R"({"scale": [[1, 0, 0], [0, 1, 0]]})", {"params: key 'scale' must be 3 rows of 3"}},
      {R"({"scale": [[1, 0, 0], [0, 1], [0, 0, 1]]})", {"key 'scale' must be 3 rows of 3"}},
      {R"({"rotation_wxyz": [1, 0, 0]})", {"key 'rotation_wxyz' must be [w, x, y, z]"}},
      {R"({"rotation_wxyz": [0, 0, 0, 0]})", {"key 'rotation_wxyz'", "non-zero norm"}},
      {R"({"mode": "vertical"})",
       {"params: key 'mode' must be one of \"off\", \"full\", \"heading\"", "\"vertical\""}},
      {R"({"mode": 1})", {"key 'mode' must be one of", "got 1"}},
      {R"({"inner": 3})", {"params.inner: must be a JSON object"}},
      {R"({"inner": {"count": 2.5}})", {"params.inner: key 'count' must be an integer"}},
      {R"({"inner": {"gain": -1}})", {"params.inner: key 'gain' must be a number >= 0", "got -1"}},
      {R"({"inner": {"gian": 1}})", {"params.inner: unknown key 'gian'"}},
      {R"({"rate": 100})", {"params: unknown key 'rate'"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.json);
    ExpectErrorContains([&] { Read(Json::parse(c.json)); }, c.parts);
  }
  ExpectErrorContains([] { Read(Json::array({1, 2})); }, {"params: must be a JSON object"});
  // Not representable in JSON text, but a C++ caller can build it.
  ExpectErrorContains(
      [] {
        Read(Json{{"rate_hz", std::nan("")}});
      },
      {"params: key 'rate_hz' must be finite"});
}

TEST(ParamsJsonTest, DirectCallsAndObject) {
  const Json j = Json::parse(R"({"beta": 0.2, "sub": {"x": 1}, "empty": {}, "none": null})");
  ParamsReader r(j, "filter 'gda' params");
  double beta = 0.1, missing = 7.0;
  r("beta", &beta, io::AtLeast(0.0));
  r("missing", &missing);
  EXPECT_EQ(beta, 0.2);
  EXPECT_EQ(missing, 7.0);
  const Json& sub = r.Object("sub");
  EXPECT_EQ(sub.at("x"), 1);
  EXPECT_EQ(r.Path("sub"), "filter 'gda' params.sub");
  EXPECT_TRUE(r.Object("absent").is_null());
  EXPECT_TRUE(r.Object("none").is_null());  // null reads as absent, as in Section()
  ExpectErrorContains([&] { r.Finish(); }, {"filter 'gda' params: unknown key 'empty'"});
  r.Object("empty");
  EXPECT_NO_THROW(r.Finish());
  ExpectErrorContains([&] { r.Object("beta"); }, {"key 'beta' must be a JSON object"});
}

/// A coefficient in [0, 1), e.g. a Gauss–Markov coefficient.
struct Coeff {
  double c = 0.1;
  template <class V>
  void Visit(V& v) {
    v("c", &c, io::ClosedOpen(0.0, 1.0));
  }
};

TEST(ParamsJsonTest, HalfOpenRangeAcceptsTheLowerBoundOnly) {
  Coeff p;
  ReadParams(Json{{"c", 0.0}}, "params", &p);
  EXPECT_EQ(p.c, 0.0);
  ReadParams(Json{{"c", 0.999}}, "params", &p);
  EXPECT_EQ(p.c, 0.999);
  const auto read = [&p](const Json& j) { ReadParams(j, "params", &p); };
  ExpectErrorContains([&] { read({{"c", 1.0}}); }, {"params: key 'c' must be in [0", "got 1"});
  ExpectErrorContains([&] { read({{"c", -0.5}}); }, {"params: key 'c' must be in [0", "got -0.5"});
  ExpectErrorContains([&] { read({{"c", "x"}}); }, {"params: key 'c' must be a number"});
  p.c = 0.25;
  EXPECT_EQ(WriteParams(p), (Json{{"c", 0.25}}));
}

TEST(ParamsJsonTest, WriterRoundTripsEveryField) {
  Outer p;
  p.rate_hz = 285.71428571428572;
  p.enabled = false;
  p.name = "broad";
  p.offset = Vec3(-1e-7, 2.5, 1e5);
  p.scale(0, 2) = 0.125;
  p.lever = Vec3(0.1, 0.2, 0.3);
  p.rotation = QuatExp(Vec3(0.1, -0.2, 0.3));
  p.mode = Mode::kOff;
  p.inner.gain = 3.0;
  const Json j = WriteParams(p);
  EXPECT_TRUE(j.at("bias").is_null());  // unset optionals are written as null
  EXPECT_EQ(j.at("mode"), "off");
  EXPECT_EQ(j.at("inner").at("gain"), 3.0);
  // Through text, at full precision.
  const Outer back = Read(Json::parse(j.dump()));
  EXPECT_EQ(back.rate_hz, p.rate_hz);
  EXPECT_EQ(back.enabled, p.enabled);
  EXPECT_EQ(back.name, p.name);
  EXPECT_EQ(back.offset, p.offset);
  EXPECT_EQ(back.scale, p.scale);
  EXPECT_FALSE(back.bias.has_value());
  ASSERT_TRUE(back.lever && back.rotation);
  EXPECT_EQ(*back.lever, *p.lever);
  EXPECT_FALSE(back.distortion.has_value());
  EXPECT_NEAR(AngleBetween(*back.rotation, *p.rotation), 0.0, 1e-15);
  EXPECT_EQ(back.mode, p.mode);
  EXPECT_EQ(back.inner.gain, p.inner.gain);
  // Written again, the same JSON (the quaternion, normalised on read, may move its last bit).
  Json again = WriteParams(back), expected = j;
  again.erase("rotation_wxyz");
  expected.erase("rotation_wxyz");
  EXPECT_EQ(again, expected);
}

}  // namespace
}  // namespace mimu::io
