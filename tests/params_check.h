// Checks of a params struct's Visit() field list (core/params.h) that every params test uses:
// every key round-trips through JSON and changes only its own member, and an unknown key is
// rejected with its key path at every level of the tree.
#ifndef MIMU_TESTS_PARAMS_CHECK_H_
#define MIMU_TESTS_PARAMS_CHECK_H_

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/params_json.h"

namespace mimu::testing {

/// The leaves of a JSON tree (non-object values) as dotted paths, in document order.
inline void CollectLeaves(const io::Json& j, const std::string& prefix,
                          std::vector<std::string>* out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string path = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_object()) {
      CollectLeaves(it.value(), path, out);
    } else {
      out->push_back(path);
    }
  }
}

/// The objects of a JSON tree as dotted paths ("" for the root).
inline void CollectObjects(const io::Json& j, const std::string& prefix,
                           std::vector<std::string>* out) {
  out->push_back(prefix);
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.value().is_object()) {
      CollectObjects(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  }
}

/// The value at a dotted path.
inline io::Json& At(io::Json& j, const std::string& path) {
  io::Json* v = &j;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    v = &(*v)[path.substr(start, dot - start)];
    if (dot == std::string::npos) return *v;
    start = dot + 1;
  }
}

/// A valid non-default value for every leaf of WriteParams(defaults), distinct across leaves:
/// numbers scaled by 1.5 plus a per-leaf offset (so positive stays positive), integers plus
/// index + 1, booleans negated; strings and nulls (enums, optionals) from `given`, which must
/// name each of them. Generated from the field list, so a field the struct gains is covered.
template <class P>
io::Json AllLeavesChanged(const P& defaults, const std::map<std::string, io::Json>& given) {
  io::Json j = io::WriteParams(defaults);
  std::vector<std::string> leaves;
  CollectLeaves(j, "", &leaves);
  int index = 0;
  for (const std::string& path : leaves) {
    ++index;
    io::Json& v = At(j, path);
    if (given.count(path) != 0) {
      v = given.at(path);
    } else if (v.is_boolean()) {
      v = !v.get<bool>();
    } else if (v.is_number_integer()) {
      v = v.get<int>() + index;
    } else if (v.is_number()) {
      v = 1.5 * v.get<double>() + 1e-3 * index;
    } else {
      ADD_FAILURE() << path << " (" << v.dump() << ") needs a value in `given`";
    }
  }
  return j;
}

/// Every leaf of `changed` read into P comes back from WriteParams (also through text), and
/// each leaf applied alone onto the defaults changes exactly that leaf.
template <class P>
void ExpectEveryKeyRoundTrips(const io::Json& changed, const std::string& where) {
  const io::Json defaults = io::WriteParams(P());
  EXPECT_EQ(io::WriteParams(io::ParamsFromJson<P>(changed, where)), changed);
  EXPECT_EQ(io::WriteParams(io::ParamsFromJson<P>(io::Json::parse(changed.dump()), where)),
            changed);
  std::vector<std::string> leaves;
  CollectLeaves(changed, "", &leaves);
  io::Json changed_copy = changed;
  for (const std::string& path : leaves) {
    io::Json one = io::Json::object();
    At(one, path) = At(changed_copy, path);
    io::Json expected = defaults;
    At(expected, path) = At(changed_copy, path);
    io::Json defaults_copy = defaults;
    EXPECT_NE(At(defaults_copy, path), At(changed_copy, path)) << path << " equals its default";
    EXPECT_EQ(io::WriteParams(io::ParamsFromJson<P>(one, where)), expected) << path;
  }
}

/// At the root and in every sub-object, an unknown key is an error naming the object's path
/// and the key.
template <class P>
void ExpectUnknownKeysRejected(const std::string& where) {
  const io::Json defaults = io::WriteParams(P());
  std::vector<std::string> objects;
  CollectObjects(defaults, "", &objects);
  for (const std::string& path : objects) {
    io::Json j = io::Json::object();
    const std::string key_path = path.empty() ? "no_such_key" : path + ".no_such_key";
    At(j, key_path) = 1;
    const std::string expected =
        where + (path.empty() ? "" : "." + path) + ": unknown key 'no_such_key'";
    try {
      io::ParamsFromJson<P>(j, where);
      ADD_FAILURE() << "no error for " << j.dump();
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), expected) << j.dump();
    }
  }
}

/// No key is listed twice in P's field list: two members under one key would be written as one
/// JSON value (and read into both), which the round trip alone cannot see.
template <class P>
void ExpectNoDuplicateKeys(const P& p) {
  const std::vector<io::ParamDoc> rows = io::DescribeParams(p);
  std::map<std::string, int> count;
  for (const io::ParamDoc& r : rows) ++count[r.path];
  for (const auto& [path, n] : count) EXPECT_EQ(n, 1) << path << " is listed " << n << " times";
  std::vector<std::string> leaves;
  CollectLeaves(io::WriteParams(p), "", &leaves);
  EXPECT_EQ(leaves.size(), rows.size());
}

}  // namespace mimu::testing

#endif  // MIMU_TESTS_PARAMS_CHECK_H_
