# The I/O library: the case-file schema and parser (config_io.hpp; config_*.cpp), JSON and CSV run outputs
# (run_output), the checkpoint, NetCDF snapshots, atomic files, provenance and hashing. It sits
# on the numerics library and below the reference, the studies and the command (app/).
add_library(kelvin_io
  config_io.cpp
  config_schema.cpp
  config_text.cpp
  config_reader.cpp
  config_overrides.cpp
  config_resolve.cpp
  config_validate.cpp
  run_output.cpp
  checkpoint.cpp
  provenance.cpp
  atomic_file.cpp
  text.cpp
  pv_csv.cpp
  snapshot_io.cpp
  snapshot_tracers.cpp
)
# Snapshots as NetCDF: Debian's libnetcdf, found with pkg-config like FFTW. GLOBAL so
# tests/test_snapshot_io can read the files back with the C API.
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET GLOBAL netcdf)
target_include_directories(kelvin_io PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(kelvin_io PUBLIC kelvin_numerics nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus PkgConfig::NETCDF)
if(KELVIN_OPENMP)
  target_link_libraries(kelvin_io PRIVATE OpenMP::OpenMP_CXX)  # provenance names the thread count
endif()
