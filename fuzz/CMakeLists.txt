# libFuzzer targets for the parsers: fuzz_config (case files and --set overrides) and
# fuzz_study (study files); fuzz_faults (non-finite and extreme values reaching the solver, in
# the configuration and in a resumed state); and fuzz_cli, a plain seeded program that runs the
# `kelvin` binary on random command lines. Only with -DKELVIN_FUZZ=ON and clang; `make fuzz`
# configures build-fuzz/ that way, builds these targets and runs them (fuzz/corpus/ seeds the
# parser targets; fuzz_faults starts from an empty corpus).
#
# The parser sources are compiled here a second time, into their own library, with
# -fsanitize=fuzzer-no-link,address,undefined (coverage for libFuzzer, and the sanitizers), so that
# the parsers are instrumented and the rest of the solver (linked from kelvin_io and kelvin_numerics, built
# plainly by clang) is not.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "KELVIN_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++, "
                      "got ${CMAKE_CXX_COMPILER_ID}")
endif()

set(KELVIN_FUZZ_SANITIZE address,undefined)
set(KELVIN_FUZZ_COMPILE -fsanitize=fuzzer-no-link,${KELVIN_FUZZ_SANITIZE} -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)

add_library(kelvin_fuzz_parsers STATIC
  ${PROJECT_SOURCE_DIR}/io/atomic_file.cpp
  ${PROJECT_SOURCE_DIR}/io/config_io.cpp
  ${PROJECT_SOURCE_DIR}/io/config_schema.cpp
  ${PROJECT_SOURCE_DIR}/io/config_text.cpp
  ${PROJECT_SOURCE_DIR}/io/config_reader.cpp
  ${PROJECT_SOURCE_DIR}/io/config_overrides.cpp
  ${PROJECT_SOURCE_DIR}/io/config_resolve.cpp
  ${PROJECT_SOURCE_DIR}/io/config_validate.cpp
  ${PROJECT_SOURCE_DIR}/solver/time/integrators.cpp
  ${PROJECT_SOURCE_DIR}/solver/diagnostics/stability.cpp
  ${PROJECT_SOURCE_DIR}/studies/study_spec.cpp
)
# toml++ header-only here, not Debian's libtomlplusplus.so: that library is built by g++, and
# clang's view of its types differs (toml::parse's table crashes at once in a clang build), and
# header-only, the TOML parser itself is instrumented and fuzzed too.
get_target_property(KELVIN_TOML_INCLUDE tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(kelvin_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_include_directories(kelvin_fuzz_parsers SYSTEM PUBLIC ${KELVIN_TOML_INCLUDE})
target_compile_definitions(kelvin_fuzz_parsers PUBLIC TOML_HEADER_ONLY=1)
target_compile_options(kelvin_fuzz_parsers PUBLIC ${KELVIN_FUZZ_COMPILE})
target_link_libraries(kelvin_fuzz_parsers PUBLIC nlohmann_json::nlohmann_json)

foreach(target fuzz_config fuzz_study fuzz_faults)
  add_executable(${target} ${target}.cpp)
  # The instrumented parsers first; what they call beyond the parsers (the integrator registry's
  # steps reach the SIMD kernels and the mean-velocity control) from the solver library itself.
  target_link_libraries(${target} PRIVATE kelvin_fuzz_parsers kelvin_io kelvin_numerics)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,${KELVIN_FUZZ_SANITIZE})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()

# The command-line fuzzer runs another process (the normally built kelvin): no instrumentation.
add_executable(fuzz_cli fuzz_cli.cpp)
set_target_properties(fuzz_cli PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
