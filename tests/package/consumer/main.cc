// A program built against the installed mimukit package (find_package + mimukit::smoother):
// smooths an IMU log with the library and writes the trajectory, which the package test
// compares with the installed `mimu smooth` on the same log and parameters.
// Usage: consumer IMU_LOG OUT.csv
#include <exception>
#include <iostream>

#include "core/io/broad_mat.h"
#include "core/io/csv.h"
#include "smoother/smoother.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: consumer IMU_LOG OUT.csv\n";
    return 2;
  }
  try {
    const mimu::ImuLog log = mimu::io::ReadImuAny(argv[1]);
    mimu::smoother::SmootherParams params;
    params.solver.num_threads = 1;  // one thread: the result does not depend on the scheduling
    const mimu::smoother::SmootherResult r = mimu::smoother::Smooth(log, params);
    mimu::io::WriteTrajectoryCsv(argv[2], r.trajectory);
    std::cout << "consumer: smoothed " << r.trajectory.size() << " of " << log.size()
              << " samples, usable " << r.summary.usable << ", final cost " << r.summary.final_cost
              << "\n";
    return r.summary.usable && r.trajectory.size() == log.size() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "consumer: error: " << e.what() << "\n";
    return 1;
  }
}
