# The command: `kelvin` and its subcommands (run, study, report, reference, keys, ...), the
# exit codes and error messages, signal handling and progress lines. The only place that uses
# CLI11. kelvin_app is everything but main(), so that the tests can call the subcommands.
add_library(kelvin_app STATIC
  interrupt.cpp
  study_cli.cpp
  reference_cli.cpp
  report_cli.cpp
  adapt_cli.cpp
)
target_include_directories(kelvin_app PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kelvin_app PUBLIC kelvin_study kelvin_reference kelvin_io CLI11::CLI11)

add_executable(kelvin main.cpp)
target_link_libraries(kelvin PRIVATE kelvin_app)
set_target_properties(kelvin PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
