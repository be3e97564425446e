// core/params.h: ranges declared in a Visit() list are checked when read (ParamsReader), when
// set in code (CheckParams) and documented (DescribeParams) from the same declaration.
#include "core/params.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/params_json.h"
#include "tests/core/expect_error.h"

namespace mimu::io {
namespace {

using mimu::testing::ExpectErrorContains;

struct Limits {
  double gain = 0.5;
  int count = 3;
  std::optional<double> scale;
  double fraction = 1.0;

  template <class V>
  void Visit(V& v) {
    v("gain", &gain, Positive());
    v("count", &count, AtLeast(1));
    v("scale", &scale, Open(-1.0, 1.0));
    v("fraction", &fraction, OpenClosed(0.0, 1.0));
  }
};

struct Tree {
  Limits limits;
  std::string name = "x";

  template <class V>
  void Visit(V& v) {
    v.Section("limits", &limits);
    v("name", &name);
  }
};

TEST(ParamsRangeTest, ContainsHonoursOpenAndClosedEndsAndRejectsNonFinite) {
  EXPECT_FALSE(Positive().Contains(0.0));
  EXPECT_TRUE(Positive().Contains(1e-300));
  EXPECT_TRUE(AtLeast(0.0).Contains(0.0));
  EXPECT_FALSE(AtLeast(0.0).Contains(-1e-12));
  EXPECT_TRUE(OpenClosed(0.0, 1.0).Contains(1.0));
  EXPECT_FALSE(OpenClosed(0.0, 1.0).Contains(0.0));
  EXPECT_FALSE(Open(-90.0, 90.0).Contains(90.0));
  EXPECT_TRUE(Closed(-1.0, 1.0).Contains(-1.0));
  EXPECT_FALSE(Closed(-1.0, 1.0).Contains(std::nan("")));
  EXPECT_FALSE(AtLeast(0.0).Contains(std::numeric_limits<double>::infinity()));
}

TEST(ParamsRangeTest, DescribeNamesTheRangeAsMessagesDo) {
  EXPECT_EQ(Positive().Describe(), "a positive number");
  EXPECT_EQ(AtLeast(0.0).Describe(), "a number >= 0");
  EXPECT_EQ(AtLeast(1).Describe(true), "an integer >= 1");
  EXPECT_EQ(OpenClosed(0.0, 1.0).Describe(), "in (0, 1]");
  EXPECT_EQ(Open(-90.0, 90.0).Describe(), "in (-90, 90)");
  EXPECT_EQ(Closed(-1.0, 1.0).Describe(), "in [-1, 1]");
}

TEST(ParamsRangeTest, ReaderRejectsOutOfRangeWithTheKeyPath) {
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"gain", 0}}}}, "p");
      },
      {"p.limits: key 'gain' must be a positive number, got 0"});
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"count", 0}}}}, "p");
      },
      {"p.limits: key 'count' must be an integer >= 1, got 0"});
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"count", 1.5}}}}, "p");
      },
      {"p.limits: key 'count' must be an integer >= 1"});
  // Larger than an int holds: an error, not a silent wrap-around (4294967297 wraps to 1).
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"count", 4294967297LL}}}}, "p");
      },
      {"p.limits: key 'count' must be an integer >= 1"});
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"scale", 1.0}}}}, "p");
      },
      {"p.limits: key 'scale' must be in (-1, 1) or null, got 1"});
  ExpectErrorContains(
      [] {
        ParamsFromJson<Tree>({{"limits", {{"fraction", 0.0}}}}, "p");
      },
      {"key 'fraction' must be in (0, 1]"});
  // In range: read; null clears an optional.
  const Tree t = ParamsFromJson<Tree>(
      {{"limits", {{"gain", 2}, {"count", 1}, {"scale", -0.5}, {"fraction", 1.0}}}}, "p");
  EXPECT_EQ(t.limits.gain, 2.0);
  EXPECT_EQ(t.limits.count, 1);
  EXPECT_EQ(t.limits.scale, -0.5);
  EXPECT_FALSE(ParamsFromJson<Tree>({{"limits", {{"scale", nullptr}}}}, "p").limits.scale);
}

TEST(ParamsRangeTest, CheckParamsAppliesTheSameRangesToValuesSetInCode) {
  Tree t;
  EXPECT_NO_THROW(CheckParams(t, "code"));
  t.limits.fraction = 1.5;
  ExpectErrorContains([&] { CheckParams(t, "code"); },
                      {"code.limits: key 'fraction' must be in (0, 1], got 1.5"});
  t = Tree();
  t.limits.scale = 3.0;
  ExpectErrorContains([&] { CheckParams(t, "code"); }, {"code.limits: key 'scale'"});
  t.limits.scale.reset();  // unset optionals are not checked
  t.limits.count = -2;
  ExpectErrorContains([&] { CheckParams(t, "code"); },
                      {"key 'count' must be an integer >= 1, got -2"});
}

TEST(ParamsRangeTest, DescribeParamsListsEveryLeafWithDefaultAndRange) {
  const std::vector<ParamDoc> rows = DescribeParams(Tree());
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].path, "limits.gain");
  EXPECT_EQ(rows[0].value, "0.5");
  EXPECT_EQ(rows[0].allowed, "a positive number");
  EXPECT_EQ(rows[1].allowed, "an integer >= 1");
  EXPECT_EQ(rows[2].path, "limits.scale");
  EXPECT_EQ(rows[2].value, "null");
  EXPECT_EQ(rows[2].allowed, "in (-1, 1), or null");
  EXPECT_EQ(rows[4].path, "name");
  EXPECT_EQ(rows[4].value, "\"x\"");
  EXPECT_EQ(rows[4].allowed, "a string");
}

}  // namespace
}  // namespace mimu::io
