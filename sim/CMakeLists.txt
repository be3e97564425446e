# mimu_sim: motion, sensor, magnetic-environment and mocap models, scenarios A–E (no globs).
add_library(mimu_sim
  magnetic.cc
  mocap.cc
  motion.cc
  random.cc
  scenario_id.cc
  scenario_io.cc
  scenario_json.cc
  scenarios.cc
  sensors.cc
)
mimu_library_interface(mimu_sim sim)
target_link_libraries(mimu_sim PUBLIC mimu_core)
