# Google Benchmark timing runs (issue 5): `make bench` runs them and writes reports/bench/.
find_package(benchmark REQUIRED)
foreach(name bench_hpm bench_sph)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE kelvin_solver benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE KELVIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
add_executable(bench_summary bench_summary.cpp)
target_link_libraries(bench_summary PRIVATE nlohmann_json::nlohmann_json)
