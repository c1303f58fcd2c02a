# GoogleTest suites, one executable per file, discovered into CTest with labels:
#   unit        building blocks (splines, kernels, models, integrators, config)
#   regression  short whole runs checked against properties known in advance
#   gate        the CI gate: second-order circulation, and every negative control caught
include(GoogleTest)

function(kelvin_test name label)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE kelvin_app GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    KELVIN_EXE="$<TARGET_FILE:kelvin>" KELVIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One OpenMP thread unless a test asks for more (the suite runs tests two at a time: two
  # processes of two threads each on two cores would stall at every OpenMP barrier).
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} ENVIRONMENT OMP_NUM_THREADS=1
                       DISCOVERY_TIMEOUT 60)
endfunction()

# The same correctness tests on two threads (they must pass on one and two), run one
# at a time so that the two threads have the two cores.
function(kelvin_test_two_threads name)
  gtest_discover_tests(${name} TEST_PREFIX "threads2." PROPERTIES LABELS threads2
                       ENVIRONMENT OMP_NUM_THREADS=2 RUN_SERIAL TRUE DISCOVERY_TIMEOUT 60)
endfunction()

kelvin_test(test_bspline unit)
# test_bspline calls CubicBSpline::weights4, which returns a v4d: on a baseline x86-64 build GCC
# notes that such a return would use memory instead of an AVX register (-Wpsabi). The function
# is always inlined (solver/grid/bspline.hpp), so no call with that ABI exists.
target_compile_options(test_bspline PRIVATE -Wno-psabi)
kelvin_test(test_hpm unit)
kelvin_test(test_quadrature unit)
kelvin_test(test_sph_kernels unit)
kelvin_test(test_sph_model unit)
kelvin_test(test_sph_circulation unit)
kelvin_test(test_xsph unit)
kelvin_test(test_disorder regression)
kelvin_test(test_integrators unit)
target_link_libraries(test_integrators PRIVATE Eigen3::Eigen)  # the only user of Eigen: the step map's Jacobian
kelvin_test(test_config unit)
kelvin_test(test_convergence unit)
kelvin_test(test_pv unit)
kelvin_test(test_patch_pv regression)
kelvin_test(test_frame_diagnostics unit)
kelvin_test(test_snapshot_io unit)
target_link_libraries(test_snapshot_io PRIVATE PkgConfig::NETCDF)  # reads the files back with the C API
kelvin_test(test_reference unit)
target_link_libraries(test_reference PRIVATE kelvin_reference)
kelvin_test(test_cli regression)
add_dependencies(test_cli kelvin)
kelvin_test(test_wave regression)
kelvin_test(test_circulation regression)
kelvin_test(test_study regression)
kelvin_test(test_work_precision regression)
kelvin_test(test_adapted regression)
add_dependencies(test_adapted kelvin)
add_dependencies(test_study kelvin)
kelvin_test(test_gate gate)
kelvin_test(test_studies_smoke regression)
kelvin_test(test_npaths regression)
kelvin_test(test_claims_smoke regression)
kelvin_test(test_robustness regression)
add_dependencies(test_robustness kelvin)
kelvin_test(test_checkpoint regression)
add_dependencies(test_checkpoint kelvin)
kelvin_test(test_threads unit)
add_dependencies(test_threads kelvin)
kelvin_test(test_spline_grid unit)
kelvin_test(test_hash unit)
kelvin_test(test_text unit)
kelvin_test(test_simd_kernels unit)
add_dependencies(test_simd_kernels kelvin)
kelvin_test_two_threads(test_hpm)
kelvin_test_two_threads(test_integrators)
kelvin_test_two_threads(test_circulation)
kelvin_test_two_threads(test_sph_model)
kelvin_test_two_threads(test_pv)
kelvin_test_two_threads(test_spline_grid)
kelvin_test_two_threads(test_simd_kernels)

# The layers' include rule (cmake/check_layers.cmake; docs/architecture.md): the numerics include
# no I/O, text-format or command-line header, no library includes CLI11, no layer a higher one.
add_test(NAME layering COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
set_tests_properties(layering PROPERTIES LABELS unit)
