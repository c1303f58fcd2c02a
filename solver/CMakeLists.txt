# The numerics library (docs/method.md): particle state and physics (core/), the spline grid
# (grid/), the SIMD kernels (simd/), HPM (hpm/), SPH (sph/), the time integrators (time/),
# tracer loops (loops/), diagnostics and PV (diagnostics/), initial conditions (initial/) and
# the run loop (run/). No file I/O, no text formats, no command line: those live in io/ and
# app/, above this library (tests/CMakeLists.txt checks the include rule).
add_library(kelvin_numerics
  grid/spline_grid.cpp
  grid/spline_plain.cpp
  simd/dispatch.cpp
  run/threads.cpp
  hpm/hpm_model.cpp
  sph/cell_list.cpp
  sph/sph_model.cpp
  sph/xsph.cpp
  time/integrators.cpp
  loops/loops.cpp
  loops/adapted.cpp
  loops/patch.cpp
  diagnostics/diagnostics.cpp
  diagnostics/stability.cpp
  diagnostics/pv.cpp
  diagnostics/patch_pv.cpp
  initial/initial.cpp
  run/run.cpp
)
target_include_directories(kelvin_numerics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kelvin_numerics PUBLIC PkgConfig::FFTW3)
if(KELVIN_OPENMP)
  target_link_libraries(kelvin_numerics PUBLIC OpenMP::OpenMP_CXX)
endif()

# The SIMD kernels (solver/simd/dispatch.hpp): the same sources compiled once per target into
# the namespace kelvin::simd_<target>, each with its -march; dispatch.cpp picks one at start.
# x86-64 builds SSE2 (baseline), AVX2 + FMA (x86-64-v3) and AVX-512 (x86-64-v4); other
# architectures the baseline only; KELVIN_NATIVE one target with the global -march=native.
set(KELVIN_KERNEL_SOURCES grid/spline_spread.cpp grid/spline_gather.cpp time/rotate_kernel.cpp sph/sph_kernels.cpp simd/kernels_table.cpp)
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
  target_sources(kelvin_numerics PRIVATE $<TARGET_OBJECTS:kelvin_kernels_${t}>)
  target_compile_definitions(kelvin_numerics PRIVATE KELVIN_SIMD_HAVE_simd_${t})
endforeach()
