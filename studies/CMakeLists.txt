# Study framework: the convergence table and its writers, the study runner.
# Case and study files (*.toml) live beside this file.
add_library(kelvin_study
  convergence.cpp
  convergence_writers.cpp
  study_spec.cpp
  study_runner.cpp
  study_cli.cpp
  report.cpp
  work_precision.cpp
)
target_include_directories(kelvin_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kelvin_study PUBLIC kelvin_solver kelvin_reference GSL::gsl nlohmann_json::nlohmann_json CLI11::CLI11
                      PRIVATE tomlplusplus::tomlplusplus)
