# The study library: study specs, the convergence table and its fits, case records and their
# store, the writers and the report page. No command-line types: the commands are in app/.
# Case and study files (*.toml) live beside this file.
add_library(kelvin_study
  convergence.cpp
  convergence_writers.cpp
  study_spec.cpp
  study_runner.cpp
  report.cpp
  work_precision.cpp
  points_needed.cpp
)
target_include_directories(kelvin_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kelvin_study PUBLIC kelvin_io kelvin_reference GSL::gsl nlohmann_json::nlohmann_json
                      PRIVATE tomlplusplus::tomlplusplus)
