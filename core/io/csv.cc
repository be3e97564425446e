// The one CSV reader/writer of mimukit (format reference: data/README.md).
//
// Reading is done on one in-memory buffer with std::from_chars, so a 360 000-row IMU log
// (≈ 21 min at 285.7 Hz) parses in a fraction of a second; no iostream is used per field.
// Error positions: "PATH:LINE:COL" where LINE is 1-based (the header is line 1) and COL is the
// 1-based field (column) number.
#include "core/io/csv.h"

#include <fcntl.h>
#include <glog/logging.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string_view>
#include <system_error>

#include "core/error.h"

namespace mimu::io {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A quaternion read from a file whose norm differs from 1 by more than this is rejected as
/// "not a unit quaternion"; below it the row is normalised (files written with fewer digits
/// than %.17g have norm errors of order 1e-6..1e-4).
constexpr double kUnitQuatTolerance = 1e-3;
/// Shortest round-trip representation of a double needs at most 24 characters.
constexpr int kMaxDoubleChars = 32;

std::string Pos(const std::string& path, int line) { return path + ":" + std::to_string(line); }
std::string Pos(const std::string& path, int line, int col) {
  return Pos(path, line) + ":" + std::to_string(col);
}
/// Line number of data row `row` (0-based): the header is line 1.
int LineOfRow(int row) { return row + 2; }

std::string FormatDouble(double v) {
  char buf[kMaxDoubleChars];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  CHECK(res.ec == std::errc()) << "to_chars failed";
  return std::string(buf, res.ptr);
}

/// The bytes of a file: a read-only memory map of regular files (no copy, pages prefaulted),
/// else a plain read into a string. Copying a large log costs more than parsing it.
class FileBytes {
 public:
  explicit FileBytes(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error(path + ": file does not exist");
    if (std::filesystem::is_directory(path, ec)) {
      throw Error(path + ": is a directory, not a file");
    }
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) throw Error(path + ": cannot open: " + std::strerror(errno));
    struct stat st;
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      void* p = ::mmap(nullptr, static_cast<size_t>(st.st_size), PROT_READ,
                       MAP_PRIVATE | MAP_POPULATE, fd, 0);
      if (p != MAP_FAILED) {
        map_ = p;
        map_size_ = static_cast<size_t>(st.st_size);
        view_ = std::string_view(static_cast<const char*>(p), map_size_);
        ::close(fd);
        return;
      }
    }
    char buf[1 << 16];
    ssize_t n;
    while ((n = ::read(fd, buf, sizeof(buf))) != 0) {
      if (n < 0) {
        if (errno == EINTR) continue;
        const std::string err = std::strerror(errno);
        ::close(fd);
        throw Error(path + ": read error: " + err);
      }
      owned_.append(buf, static_cast<size_t>(n));
    }
    ::close(fd);
    view_ = owned_;
  }
  ~FileBytes() {
    if (map_ != nullptr) ::munmap(map_, map_size_);
  }
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  std::string_view view() const { return view_; }

 private:
  void* map_ = nullptr;
  size_t map_size_ = 0;
  std::string owned_;
  std::string_view view_;
};

/// Trims spaces and tabs from both ends of [b, e).
void Trim(const char** b, const char** e) {
  while (*b < *e && (**b == ' ' || **b == '\t')) ++*b;
  while (*e > *b && ((*e)[-1] == ' ' || (*e)[-1] == '\t')) --*e;
}

bool IsNanLiteral(const char* b, const char* e) {
  const size_t n = static_cast<size_t>(e - b);
  if (n != 3 && n != 4) return false;
  if (n == 4 && *b != '-' && *b != '+') return false;
  const char* s = n == 4 ? b + 1 : b;
  return (s[0] == 'n' || s[0] == 'N') && (s[1] == 'a' || s[1] == 'A') &&
         (s[2] == 'n' || s[2] == 'N');
}

/// Parses one numeric field; false when it is not a number. Empty and nan/NaN are NaN.
bool ParseField(const char* b, const char* e, double* out) {
  Trim(&b, &e);
  if (b == e || IsNanLiteral(b, e)) {
    *out = kNaN;
    return true;
  }
  const char* s = b;
  if (*s == '+') ++s;  // from_chars does not accept a leading '+'
  const auto res = std::from_chars(s, e, *out);
  return res.ec == std::errc() && res.ptr == e;
}

/// Splits a line [b, e) at commas into `fields` (pairs of pointers).
void SplitLine(const char* b, const char* e, std::vector<std::pair<const char*, const char*>>* f) {
  f->clear();
  const char* start = b;
  for (const char* p = b; p < e; ++p) {
    if (*p == ',') {
      f->emplace_back(start, p);
      start = p + 1;
    }
  }
  f->emplace_back(start, e);
}

/// Next line of `content` starting at *pos; strips "\r\n" / "\n". False at the end.
bool NextLine(std::string_view content, size_t* pos, const char** b, const char** e) {
  if (*pos >= content.size()) return false;
  const char* data = content.data();
  const void* nl = std::memchr(data + *pos, '\n', content.size() - *pos);
  const size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - data) : content.size();
  *b = data + *pos;
  *e = data + end;
  if (*e > *b && (*e)[-1] == '\r') --*e;
  *pos = end + 1;
  return true;
}

bool IsBlank(const char* b, const char* e) {
  Trim(&b, &e);
  return b == e;
}

/// The 1-based field number of a column, for error positions.
int ColOf(int index) { return index + 1; }

/// Checks that t is finite and strictly increasing, with the line of the offending row.
void CheckTimestamps(const CsvTable& table, const VecX& t) {
  const int col = ColOf(table.Find("t"));
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    const int line = LineOfRow(static_cast<int>(i));
    if (!std::isfinite(t[i])) {
      throw Error(Pos(table.path, line, col) + ": timestamp 't' is not finite (" +
                  FormatDouble(t[i]) + ")");
    }
    if (i > 0 && !(t[i] > t[i - 1])) {
      throw Error(Pos(table.path, line, col) + ": timestamp " + FormatDouble(t[i]) +
                  (t[i] == t[i - 1] ? " duplicates" : " is before") + " the previous one " +
                  FormatDouble(t[i - 1]) + " (line " + std::to_string(line - 1) +
                  "); timestamps must be strictly increasing");
    }
  }
}

/// Fills an N x 3 block from three named columns, optionally requiring finite values.
MatX3 ReadVec3Columns(const CsvTable& table, const std::string& prefix, bool require_finite) {
  MatX3 m(table.rows(), 3);
  const char* axes[3] = {"_x", "_y", "_z"};
  for (int k = 0; k < 3; ++k) {
    const std::string name = prefix + axes[k];
    const VecX& c = table.Require(name);
    if (require_finite) {
      for (Eigen::Index i = 0; i < c.size(); ++i) {
        if (!std::isfinite(c[i])) {
          throw Error(Pos(table.path, LineOfRow(static_cast<int>(i)), ColOf(table.Find(name))) +
                      ": '" + name + "' is not finite (" + FormatDouble(c[i]) +
                      "); IMU samples must be finite numbers");
        }
      }
    }
    m.col(k) = c;
  }
  return m;
}

/// True when any of PREFIX_x/_y/_z is present; then all three are required.
bool HasVec3(const CsvTable& table, const std::string& prefix) {
  const bool any = table.Find(prefix + "_x") >= 0 || table.Find(prefix + "_y") >= 0 ||
                   table.Find(prefix + "_z") >= 0;
  if (!any) return false;
  for (const char* axis : {"_x", "_y", "_z"}) {
    if (table.Find(prefix + axis) < 0) {
      throw Error(table.path + ": missing required column '" + prefix + axis + "' (the other " +
                  prefix + " columns are present)");
    }
  }
  return true;
}

/// Reads qw,qx,qy,qz into rows [w x y z]. Rows with any NaN component must be entirely NaN
/// (a gap); other rows must be finite and unit within kUnitQuatTolerance and are normalised.
MatX4 ReadQuatColumns(const CsvTable& table) {
  const char* names[4] = {"qw", "qx", "qy", "qz"};
  MatX4 q(table.rows(), 4);
  for (int k = 0; k < 4; ++k) q.col(k) = table.Require(names[k]);
  const int col_w = ColOf(table.Find("qw"));
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    const int line = LineOfRow(static_cast<int>(i));
    const int nan_count = static_cast<int>(q.row(i).array().isNaN().count());
    if (nan_count == 4) continue;  // a gap
    if (nan_count > 0) {
      throw Error(Pos(table.path, line, col_w) +
                  ": quaternion is partly empty/NaN; a gap must leave all of qw,qx,qy,qz empty");
    }
    if (!q.row(i).allFinite()) {
      throw Error(Pos(table.path, line, col_w) + ": quaternion is not finite");
    }
    const double norm = q.row(i).norm();
    if (std::abs(norm - 1.0) > kUnitQuatTolerance) {
      throw Error(Pos(table.path, line, col_w) + ": quaternion is not unit (norm " +
                  FormatDouble(norm) + ")");
    }
    q.row(i) /= norm;
  }
  return q;
}

/// A column's last formatted value: a value bitwise equal to the previous row's reuses its text
/// (piecewise-constant columns such as the smoother's bias and flags are common).
struct LastField {
  uint64_t bits = 0;
  bool valid = false;
  char text[kMaxDoubleChars];
  int size = 0;
};

void AppendRow(std::string* out, const std::vector<const VecX*>& cols, Eigen::Index i,
               std::vector<LastField>* last) {
  for (size_t c = 0; c < cols.size(); ++c) {
    if (c > 0) out->push_back(',');
    const double v = (*cols[c])[i];
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof(bits));
    LastField& f = (*last)[c];
    if (!f.valid || f.bits != bits) {
      const auto res = std::to_chars(f.text, f.text + sizeof(f.text), v);
      f.size = static_cast<int>(res.ptr - f.text);
      f.bits = bits;
      f.valid = true;
    }
    out->append(f.text, static_cast<size_t>(f.size));
  }
  out->push_back('\n');
}

std::string FormatTable(const CsvTable& table) {
  CHECK_EQ(table.names.size(), table.columns.size()) << "CsvTable names/columns disagree";
  CHECK(!table.names.empty()) << "CsvTable without columns";
  std::string out;
  std::vector<const VecX*> cols;
  for (size_t c = 0; c < table.names.size(); ++c) {
    const std::string& name = table.names[c];
    CHECK(!name.empty() && name.find_first_of(",\n\r\"") == std::string::npos)
        << "bad CSV column name '" << name << "'";
    CHECK_EQ(table.columns[c].size(), table.columns[0].size()) << "column " << name;
    if (c > 0) out.push_back(',');
    out += name;
    cols.push_back(&table.columns[c]);
  }
  out.push_back('\n');
  const Eigen::Index n = table.columns[0].size();
  out.reserve(out.size() + static_cast<size_t>(n) * cols.size() * 20);
  std::vector<LastField> last(cols.size());
  for (Eigen::Index i = 0; i < n; ++i) AppendRow(&out, cols, i, &last);
  return out;
}

void AddColumn(CsvTable* t, const std::string& name, const VecX& v) {
  t->names.push_back(name);
  t->columns.push_back(v);
}

}  // namespace

int CsvTable::Find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

const VecX& CsvTable::Require(const std::string& name) const {
  const int i = Find(name);
  if (i < 0) throw Error(path + ": missing required column '" + name + "'");
  return columns[static_cast<size_t>(i)];
}

CsvTable ReadCsv(const std::string& path) {
  const FileBytes bytes(path);
  const std::string_view content = bytes.view();
  if (content.empty()) throw Error(path + ": file is empty");
  CsvTable table;
  table.path = path;

  size_t pos = 0;
  // A UTF-8 byte order mark (written by some spreadsheet programs) is not part of the header.
  if (content.substr(0, 3) == "\xEF\xBB\xBF") pos = 3;
  const char* b;
  const char* e;
  if (!NextLine(content, &pos, &b, &e) || IsBlank(b, e)) {
    throw Error(Pos(path, 1) + ": missing header row (expected column names such as 't,...')");
  }
  std::vector<std::pair<const char*, const char*>> fields;
  SplitLine(b, e, &fields);
  std::map<std::string, int> seen;
  for (size_t c = 0; c < fields.size(); ++c) {
    const char* nb = fields[c].first;
    const char* ne = fields[c].second;
    Trim(&nb, &ne);
    std::string name(nb, ne);
    const int col = static_cast<int>(c) + 1;
    if (name.empty()) throw Error(Pos(path, 1, col) + ": empty column name in header");
    double dummy;
    if (ParseField(nb, ne, &dummy)) {
      throw Error(Pos(path, 1, col) + ": missing header row (first line has the number '" + name +
                  "' where a column name is expected)");
    }
    const auto it = seen.find(name);
    if (it != seen.end()) {
      throw Error(Pos(path, 1, col) + ": duplicate column name '" + name + "' (also column " +
                  std::to_string(it->second) + ")");
    }
    seen.emplace(name, col);
    table.names.push_back(std::move(name));
  }

  const size_t ncols = table.names.size();
  // Columns are sized once from the number of remaining lines (an upper bound on the data
  // rows) and trimmed at the end, so no staging copy is made.
  // (pos is one past the end when the header line has no trailing newline.)
  const std::string_view data = content.substr(std::min(pos, content.size()));
  const Eigen::Index max_rows =
      static_cast<Eigen::Index>(std::count(data.begin(), data.end(), '\n')) +
      (data.empty() || data.back() == '\n' ? 0 : 1);
  table.columns.assign(ncols, VecX(max_rows));
  std::vector<double*> out(ncols);
  for (size_t c = 0; c < ncols; ++c) out[c] = table.columns[c].data();
  int line = 1;
  Eigen::Index rows = 0;
  int blank_line = 0;  // first blank line seen (allowed only at the end of the file)
  while (NextLine(content, &pos, &b, &e)) {
    ++line;
    if (IsBlank(b, e)) {
      if (blank_line == 0) blank_line = line;
      continue;
    }
    if (blank_line != 0) {
      throw Error(Pos(path, blank_line) +
                  ": blank line inside the data (wrong field count: 0, "
                  "expected " +
                  std::to_string(ncols) + ")");
    }
    SplitLine(b, e, &fields);
    if (fields.size() != ncols) {
      throw Error(Pos(path, line) + ": wrong field count: " + std::to_string(fields.size()) +
                  ", expected " + std::to_string(ncols) + " (as in the header)");
    }
    for (size_t c = 0; c < ncols; ++c) {
      if (!ParseField(fields[c].first, fields[c].second, &out[c][rows])) {
        const char* fb = fields[c].first;
        const char* fe = fields[c].second;
        Trim(&fb, &fe);
        throw Error(Pos(path, line, static_cast<int>(c) + 1) + ": field '" + table.names[c] +
                    "' is not a number: '" + std::string(fb, fe) + "'");
      }
    }
    ++rows;
  }
  if (rows < max_rows) {
    for (auto& col : table.columns) col.conservativeResize(rows);
  }
  return table;
}

void WriteCsv(const std::string& path, const CsvTable& table) {
  WriteFileAtomic(path, FormatTable(table));
}

ImuLog ReadImuCsv(const std::string& path) {
  const CsvTable table = ReadCsv(path);
  if (table.rows() == 0) throw Error(path + ": no data rows after the header");
  ImuLog log;
  log.t = table.Require("t");
  // Required columns are checked before any value so a missing column is reported as such.
  for (const char* name : {"gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"}) {
    table.Require(name);
  }
  CheckTimestamps(table, log.t);
  log.gyr = ReadVec3Columns(table, "gyr", /*require_finite=*/true);
  log.acc = ReadVec3Columns(table, "acc", /*require_finite=*/true);
  if (HasVec3(table, "mag")) {
    log.mag = ReadVec3Columns(table, "mag", /*require_finite=*/true);
  } else {
    log.mag.resize(0, 3);
  }
  return log;
}

void WriteImuCsv(const std::string& path, const ImuLog& log) {
  log.Validate(path);
  CsvTable t;
  AddColumn(&t, "t", log.t);
  AddColumn(&t, "gyr_x", log.gyr.col(0));
  AddColumn(&t, "gyr_y", log.gyr.col(1));
  AddColumn(&t, "gyr_z", log.gyr.col(2));
  AddColumn(&t, "acc_x", log.acc.col(0));
  AddColumn(&t, "acc_y", log.acc.col(1));
  AddColumn(&t, "acc_z", log.acc.col(2));
  if (log.has_mag()) {
    AddColumn(&t, "mag_x", log.mag.col(0));
    AddColumn(&t, "mag_y", log.mag.col(1));
    AddColumn(&t, "mag_z", log.mag.col(2));
  }
  WriteCsv(path, t);
}

Trajectory ReadTrajectoryCsv(const std::string& path) {
  const CsvTable table = ReadCsv(path);
  if (table.rows() == 0) throw Error(path + ": no data rows after the header");
  Trajectory traj;
  traj.t = table.Require("t");
  for (const char* name : {"qw", "qx", "qy", "qz"}) table.Require(name);
  CheckTimestamps(table, traj.t);
  traj.q_wxyz = ReadQuatColumns(table);
  if (HasVec3(table, "gyr_bias")) {
    traj.gyr_bias = ReadVec3Columns(table, "gyr_bias", /*require_finite=*/false);
    for (Eigen::Index i = 0; i < traj.gyr_bias.rows(); ++i) {
      if ((traj.gyr_bias.row(i).array().isInf()).any()) {
        throw Error(Pos(path, LineOfRow(static_cast<int>(i)), ColOf(table.Find("gyr_bias_x"))) +
                    ": gyr_bias is infinite");
      }
    }
  } else {
    traj.gyr_bias.resize(0, 3);
  }
  static const char* const kTyped[] = {"t",  "qw",         "qx",         "qy",
                                       "qz", "gyr_bias_x", "gyr_bias_y", "gyr_bias_z"};
  for (size_t c = 0; c < table.names.size(); ++c) {
    bool typed = false;
    for (const char* name : kTyped) typed = typed || table.names[c] == name;
    if (!typed) traj.extra.Set(table.names[c], table.columns[c]);
  }
  return traj;
}

void WriteTrajectoryCsv(const std::string& path, const Trajectory& traj) {
  traj.Validate(path);
  CsvTable t;
  AddColumn(&t, "t", traj.t);
  const char* names[4] = {"qw", "qx", "qy", "qz"};
  for (int k = 0; k < 4; ++k) AddColumn(&t, names[k], traj.q_wxyz.col(k));
  if (traj.has_bias()) {
    AddColumn(&t, "gyr_bias_x", traj.gyr_bias.col(0));
    AddColumn(&t, "gyr_bias_y", traj.gyr_bias.col(1));
    AddColumn(&t, "gyr_bias_z", traj.gyr_bias.col(2));
  }
  for (const auto& c : traj.extra.columns) {
    CHECK_LT(t.Find(c.first), 0) << "extra column '" << c.first << "' shadows a typed column";
    AddColumn(&t, c.first, c.second);
  }
  WriteCsv(path, t);
}

MocapLog ReadMocapCsv(const std::string& path) {
  const CsvTable table = ReadCsv(path);
  if (table.rows() == 0) throw Error(path + ": no data rows after the header");
  MocapLog log;
  log.t = table.Require("t");
  CheckTimestamps(table, log.t);
  const bool has_q = table.Find("qw") >= 0 || table.Find("qx") >= 0 || table.Find("qy") >= 0 ||
                     table.Find("qz") >= 0;
  if (has_q) {
    log.q_wxyz = ReadQuatColumns(table);
  } else {
    log.q_wxyz.resize(0, 4);
  }
  // Markers m<k>_x/_y/_z, k = 0..M-1 without holes: a column m3_x without m2_x is an error
  // rather than a silently dropped marker.
  int max_marker = -1;
  for (const auto& name : table.names) {
    // "m<k>_<axis>" with k a plain decimal int (from_chars refuses one that overflows).
    int k = -1;
    const char* b = name.data();
    const char* e = b + name.size();
    if (name.size() < 4 || name[0] != 'm' || name[1] < '0' || name[1] > '9') continue;
    const auto res = std::from_chars(b + 1, e, k);
    if (res.ec != std::errc() || e - res.ptr != 2 || res.ptr[0] != '_') continue;
    const char axis = res.ptr[1];
    if ((axis == 'x' || axis == 'y' || axis == 'z') &&
        name == "m" + std::to_string(k) + "_" + axis) {
      max_marker = std::max(max_marker, k);
    }
  }
  const int num_markers = max_marker + 1;
  // Every marker column must be there before any is allocated: a lone 'm941310544_x' names
  // the missing 'm0_x' instead of asking for 3·10⁹ columns.
  for (int k = 0; k < num_markers; ++k) {
    for (int a = 0; a < 3; ++a) {
      const std::string name = "m" + std::to_string(k) + "_" + "xyz"[a];
      if (table.Find(name) < 0) {
        throw Error(path + ": missing required column '" + name + "' (markers must be m0.." + "m" +
                    std::to_string(max_marker) + " with _x,_y,_z each)");
      }
    }
  }
  log.markers.resize(table.rows(), 3 * num_markers);
  for (int k = 0; k < num_markers; ++k) {
    const std::string prefix = "m" + std::to_string(k);
    for (int a = 0; a < 3; ++a) {
      const std::string name = prefix + "_" + "xyz"[a];
      const VecX& c = table.Require(name);
      for (Eigen::Index i = 0; i < c.size(); ++i) {
        if (std::isinf(c[i])) {
          throw Error(Pos(path, LineOfRow(static_cast<int>(i)), ColOf(table.Find(name))) + ": '" +
                      name + "' is infinite (use an empty field for a missing marker)");
        }
      }
      log.markers.col(3 * k + a) = c;
    }
  }
  return log;
}

void WriteMocapCsv(const std::string& path, const MocapLog& log) {
  CsvTable t;
  AddColumn(&t, "t", log.t);
  if (log.has_orientation()) {
    CHECK_EQ(log.q_wxyz.rows(), log.t.size());
    const char* names[4] = {"qw", "qx", "qy", "qz"};
    for (int k = 0; k < 4; ++k) AddColumn(&t, names[k], log.q_wxyz.col(k));
  }
  if (log.markers.cols() > 0) {
    CHECK_EQ(log.markers.rows(), log.t.size());
    CHECK_EQ(log.markers.cols() % 3, 0);
  }
  for (int k = 0; k < log.num_markers(); ++k) {
    for (int a = 0; a < 3; ++a) {
      AddColumn(&t, "m" + std::to_string(k) + "_" + "xyz"[a], log.markers.col(3 * k + a));
    }
  }
  WriteCsv(path, t);
}

namespace {

/// The open OutputTransaction's state: staged (temporary, target) pairs in write order and the
/// directories it created, deepest last. Guarded by its mutex (estimators may write from
/// worker threads).
struct StagedOutputs {
  std::mutex mutex;
  bool open = false;
  bool left = false;  ///< LeaveOutputTransaction() closed it: Commit() has nothing to do
  std::vector<std::pair<std::string, std::string>> files;
  std::vector<std::filesystem::path> dirs;
};
StagedOutputs& Staged() {
  static StagedOutputs* s = new StagedOutputs();  // never destroyed: usable during exit
  return *s;
}

/// Removes the staged temporaries and the created directories (those left empty), and closes.
void DiscardStaged(StagedOutputs* s) {
  for (const auto& f : s->files) ::unlink(f.first.c_str());
  for (auto it = s->dirs.rbegin(); it != s->dirs.rend(); ++it) {
    std::error_code ec;
    if (std::filesystem::is_empty(*it, ec)) std::filesystem::remove(*it, ec);
  }
  s->files.clear();
  s->dirs.clear();
  s->open = false;
}

}  // namespace

OutputTransaction::OutputTransaction() {
  StagedOutputs& s = Staged();
  std::lock_guard<std::mutex> lock(s.mutex);
  CHECK(!s.open) << "OutputTransaction: one is already open";
  s.open = true;
}

OutputTransaction::~OutputTransaction() {
  StagedOutputs& s = Staged();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (s.open) DiscardStaged(&s);
  s.left = false;
}

void OutputTransaction::Commit() {
  StagedOutputs& s = Staged();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (s.left) {
    s.left = false;
    return;
  }
  CHECK(s.open) << "OutputTransaction: Commit() twice";
  for (size_t i = 0; i < s.files.size(); ++i) {
    const std::string tmp = s.files[i].first, target = s.files[i].second;
    if (std::rename(tmp.c_str(), target.c_str()) != 0) {
      const std::string err = std::strerror(errno);
      // Files [0, i) are in place; delete the rest. Directories stay: they may hold them.
      s.files.erase(s.files.begin(), s.files.begin() + static_cast<std::ptrdiff_t>(i));
      s.dirs.clear();
      DiscardStaged(&s);
      throw Error(target + ": cannot rename temporary file into place: " + err);
    }
  }
  s.files.clear();
  s.dirs.clear();
  s.open = false;
}

void LeaveOutputTransaction() {
  StagedOutputs& s = Staged();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.open) return;
  for (const auto& [tmp, target] : s.files) {
    if (std::rename(tmp.c_str(), target.c_str()) != 0) {
      const std::string err = std::strerror(errno);
      DiscardStaged(&s);
      throw Error(target + ": cannot rename temporary file into place: " + err);
    }
  }
  s.files.clear();
  s.dirs.clear();
  s.open = false;
  s.left = true;
}

void CreateOutputDirectories(const std::string& dir) {
  // The missing ancestors, outermost first, so a failed run can remove exactly those.
  std::vector<std::filesystem::path> missing;
  std::error_code ec;
  for (std::filesystem::path p = std::filesystem::absolute(dir, ec).lexically_normal();
       !p.empty() && !std::filesystem::exists(p, ec); p = p.parent_path()) {
    missing.insert(missing.begin(), p);
    if (p == p.parent_path()) break;
  }
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir + ": cannot create directory: " + ec.message());
  if (!std::filesystem::is_directory(dir, ec)) throw Error(dir + ": is not a directory");
  StagedOutputs& s = Staged();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (s.open) s.dirs.insert(s.dirs.end(), missing.begin(), missing.end());
}

bool EndsWithoutNewline(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path + ": file does not exist");
  if (!std::filesystem::is_regular_file(path, ec)) return false;  // a pipe is read only once
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open: " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  if (in.tellg() <= 0) return false;
  in.seekg(-1, std::ios::end);
  char last = 0;
  if (!in.get(last)) throw Error(path + ": read error at its last byte");
  return last != '\n';
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::filesystem::path target(path);
  std::error_code dir_ec;
  if (std::filesystem::is_directory(target, dir_ec)) {
    throw Error(path + ": is a directory; cannot write the output there");
  }
  const std::filesystem::path dir =
      target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    throw Error(path + ": cannot create a temporary file in '" + dir.string() +
                "': " + std::strerror(errno));
  }
  const std::string tmp(name.data());
  size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw Error(path + ": write failed: " + err);
    }
    written += static_cast<size_t>(n);
  }
  // mkstemp creates 0600; give the file the usual permissions (subject to the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::close(fd) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(path + ": write failed: " + err);
  }
  StagedOutputs& s = Staged();
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.open) {
      // A second write of the same target in one run replaces the first.
      for (auto it = s.files.begin(); it != s.files.end(); ++it) {
        if (it->second == path) {
          ::unlink(it->first.c_str());
          s.files.erase(it);
          break;
        }
      }
      s.files.emplace_back(tmp, path);
      return;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw Error(path + ": cannot rename temporary file into place: " + err);
  }
}

}  // namespace mimu::io
