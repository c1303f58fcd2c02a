# The solver library: physics, particle state, SPH and HPM models, integrators, loops,
# diagnostics, initial conditions, configuration, and the run loop. The one main(),
# kelvin_main.cpp, is built at the top level because it also links the study framework.
add_library(kelvin_solver
  spline_grid.cpp
  spline_spread.cpp
  spline_gather.cpp
  threads.cpp
  hpm/hpm_model.cpp
  sph/cell_list.cpp
  sph/sph_model.cpp
  integrators.cpp
  loops.cpp
  diagnostics.cpp
  stability.cpp
  interrupt.cpp
  pv.cpp
  initial.cpp
  run.cpp
  checkpoint.cpp
  config_io.cpp
  run_output.cpp
  provenance.cpp
  atomic_file.cpp
  snapshot_io.cpp
)
# Snapshots as NetCDF (issue 6): Debian's libnetcdf, found with pkg-config like FFTW. GLOBAL so
# tests/test_snapshot_io can read the files back with the C API.
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET GLOBAL netcdf)
target_include_directories(kelvin_solver PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(kelvin_solver PUBLIC PkgConfig::FFTW3 Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus PkgConfig::NETCDF)
if(KELVIN_OPENMP)
  target_link_libraries(kelvin_solver PUBLIC OpenMP::OpenMP_CXX)
endif()
