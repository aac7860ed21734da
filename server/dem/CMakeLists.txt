# The DEM core: Eigen + OpenMP only (DESIGN.md; OpenMP for its vector loops and the
# default thread count, its own team for the passes). No gRPC, protobuf or SQLite here.
add_library(snowpile_dem STATIC
  clump.cpp
  contact/pair_model.cpp
  freezing/freezer.cpp
  insertion/hopper.cpp
  io/checkpoint.cpp
  io/particles_io.cpp
  metrics/pile.cpp
  integrate/rotation.cpp
  materials.cpp
  neighbor/verlet_list.cpp
  parallel.cpp
  scenes/impact.cpp
  scenes/pulloff.cpp
  scenes/repose.cpp
  simulation.cpp
  walls/wall.cpp
)
target_include_directories(snowpile_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_dem PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_definitions(snowpile_dem PUBLIC SNOWPILE_CORE_VERSION="${SNOWPILE_CORE_VERSION}")
# sqrt without the errno branch and libm call: the contact loop takes several a
# contact and never passes a negative (docs/performance.md). No trap handler is
# ever installed (NaNs are found by value, in the health check), and without
# trapping math gcc arranges the per-body passes' arithmetic more freely: 1.4%
# fewer instructions in the small pile, all in Simulation::step, the same
# results to the bit (docs/performance.md, fifteenth round).
target_compile_options(snowpile_dem PRIVATE -fno-math-errno -fno-trapping-math)
