// WriteScenario lives apart from RunScenario so that code which only generates data in memory
// does not pull in the CSV/JSON writers; truth.json is TruthJson() of sim/scenario_json.h.
#include <filesystem>

#include "core/error.h"
#include "core/io/csv.h"
#include "core/io/json_io.h"
#include "sim/scenario_json.h"
#include "sim/scenarios.h"

namespace mimu::sim {

void WriteScenario(const SimOutput& out, const std::string& out_dir) {
  io::CreateOutputDirectories(out_dir);
  const std::filesystem::path dir(out_dir);
  io::WriteImuCsv((dir / "imu.csv").string(), out.imu);
  io::WriteMocapCsv((dir / "mocap.csv").string(), out.mocap);
  io::WriteTrajectoryCsv((dir / "truth.csv").string(), out.truth);
  io::WriteJsonFile((dir / "truth.json").string(), TruthJson(out));
}

}  // namespace mimu::sim
