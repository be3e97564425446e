// CSV logs with a header row naming the columns (format reference: data/README.md).
// Column order is free and extra columns are kept in a table but ignored by the typed readers;
// required columns are checked strictly. Every error names file, line (1-based, the header is
// line 1) and column where known. Writers go to a temporary file in the target directory that
// is renamed into place (atomic).
#ifndef MIMU_CORE_IO_CSV_H_
#define MIMU_CORE_IO_CSV_H_

#include <string>
#include <vector>

#include "core/types.h"

namespace mimu::io {

/// A parsed numeric CSV: header names and one column vector per name. Empty fields and the
/// literals nan/NaN parse as NaN; anything else non-numeric is an error.
struct CsvTable {
  std::string path;
  std::vector<std::string> names;
  std::vector<VecX> columns;
  int rows() const { return columns.empty() ? 0 : static_cast<int>(columns[0].size()); }
  /// Index of a column or -1.
  int Find(const std::string& name) const;
  /// The column; throws mimu::Error "PATH: missing required column 'NAME'" when absent.
  const VecX& Require(const std::string& name) const;
};

/// Reads a CSV file. Throws mimu::Error on: unreadable or empty file, missing header, duplicate
/// column names, wrong field count, non-numeric field.
CsvTable ReadCsv(const std::string& path);
/// Writes a table (full precision) atomically.
void WriteCsv(const std::string& path, const CsvTable& table);

/// IMU log: t,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z[,mag_x,mag_y,mag_z]. Rejects NaN/Inf in IMU
/// columns and non-increasing or duplicate timestamps (with the line number).
ImuLog ReadImuCsv(const std::string& path);
void WriteImuCsv(const std::string& path, const ImuLog& log);

/// Trajectory: t,qw,qx,qy,qz[,gyr_bias_x,gyr_bias_y,gyr_bias_z][,<any other named column>].
/// Every extra column is carried in Trajectory::extra. Empty/NaN quaternion rows are gaps.
Trajectory ReadTrajectoryCsv(const std::string& path);
void WriteTrajectoryCsv(const std::string& path, const Trajectory& traj);

/// Mocap log: t[,qw,qx,qy,qz][,m0_x,m0_y,m0_z,m1_x,...]; NaN/empty for missing frames.
MocapLog ReadMocapCsv(const std::string& path);
void WriteMocapCsv(const std::string& path, const MocapLog& log);

/// True when the (readable, non-empty) file at `path` does not end with a newline: its last
/// line may have been cut short, which reads as valid when the cut falls inside a number
/// (every CSV writer of the toolkit ends each line with one). Throws mimu::Error when the file
/// cannot be read.
bool EndsWithoutNewline(const std::string& path);

/// Writes `content` to `path` atomically (temporary file in the same directory + rename).
/// While an OutputTransaction is open, the file is staged instead (see below).
void WriteFileAtomic(const std::string& path, const std::string& content);

/// All-or-nothing outputs for a run that writes several files: while one is open (process-wide;
/// at most one at a time), WriteFileAtomic leaves each file as its temporary beside the target
/// and CreateOutputDirectories remembers the directories it made. Commit() renames every staged
/// file into place; destruction without Commit() deletes the temporaries and the directories
/// made, so a run that fails after writing some outputs leaves none behind and the files that
/// were there before are untouched. `mimu` opens one around every subcommand (apps/main.cc).
class OutputTransaction {
 public:
  OutputTransaction();
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  /// Renames the staged files into place, in the order written. Throws mimu::Error naming the
  /// file when a rename fails (the files not yet renamed are then deleted).
  void Commit();
};

/// Creates `dir` and its missing parents (mimu::Error naming it on failure); inside an
/// OutputTransaction the ones it creates are removed again when the run fails.
void CreateOutputDirectories(const std::string& dir);

/// For a subcommand that keeps its own all-or-nothing outputs (mimu batch: each log's directory
/// is renamed into place complete): renames the files staged so far into place and closes the
/// open transaction, so that later writes go straight to their targets (each still atomic);
/// the transaction's Commit() then does nothing. No transaction open: nothing happens.
void LeaveOutputTransaction();

}  // namespace mimu::io

#endif  // MIMU_CORE_IO_CSV_H_
