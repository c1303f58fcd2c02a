# The solver library: physics, particle state, SPH and HPM models, integrators, loops,
# diagnostics, initial conditions, configuration, and the run loop. The one main(),
# kelvin_main.cpp, is built at the top level because it also links the study framework.
add_library(kelvin_solver
  spline_grid.cpp
  spline_plain.cpp
  simd/dispatch.cpp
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
# Snapshots as NetCDF: Debian's libnetcdf, found with pkg-config like FFTW. GLOBAL so
# tests/test_snapshot_io can read the files back with the C API.
pkg_check_modules(NETCDF REQUIRED IMPORTED_TARGET GLOBAL netcdf)
target_include_directories(kelvin_solver PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(kelvin_solver PUBLIC PkgConfig::FFTW3 Eigen3::Eigen nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus PkgConfig::NETCDF)
if(KELVIN_OPENMP)
  target_link_libraries(kelvin_solver PUBLIC OpenMP::OpenMP_CXX)
endif()

# The SIMD kernels (solver/simd/dispatch.hpp): the same sources compiled once per target into
# the namespace kelvin::simd_<target>, each with its -march; dispatch.cpp picks one at start.
# x86-64 builds SSE2 (baseline), AVX2 + FMA (x86-64-v3) and AVX-512 (x86-64-v4); other
# architectures the baseline only; KELVIN_NATIVE one target with the global -march=native.
set(KELVIN_KERNEL_SOURCES spline_spread.cpp spline_gather.cpp rotate_kernel.cpp sph/sph_kernels.cpp simd/kernels_table.cpp)
if(KELVIN_NATIVE)
  set(_kelvin_simd_targets native)
  set(_march_native "")
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_kelvin_simd_targets sse2 avx2 avx512)
  set(_march_sse2 -march=x86-64)
  set(_march_avx2 -march=x86-64-v3)
  set(_march_avx512 -march=x86-64-v4)
else()
  set(_kelvin_simd_targets sse2)  # the baseline (named neon on aarch64)
  set(_march_sse2 "")
endif()
set(KELVIN_SIMD_TARGETS ${_kelvin_simd_targets} CACHE INTERNAL "SIMD targets the kernels are built for")
foreach(t ${_kelvin_simd_targets})
  add_library(kelvin_kernels_${t} OBJECT ${KELVIN_KERNEL_SOURCES})
  target_compile_definitions(kelvin_kernels_${t} PRIVATE KELVIN_SIMD_NS=simd_${t})
  # -Wno-psabi: the kernels pass vectors only between their own inline functions.
  target_compile_options(kelvin_kernels_${t} PRIVATE ${_march_${t}} -Wno-psabi)
  target_include_directories(kelvin_kernels_${t} PRIVATE ${PROJECT_SOURCE_DIR})
  if(KELVIN_OPENMP)
    target_link_libraries(kelvin_kernels_${t} PRIVATE OpenMP::OpenMP_CXX)
  endif()
  target_sources(kelvin_solver PRIVATE $<TARGET_OBJECTS:kelvin_kernels_${t}>)
  target_compile_definitions(kelvin_solver PRIVATE KELVIN_SIMD_HAVE_simd_${t})
endforeach()
