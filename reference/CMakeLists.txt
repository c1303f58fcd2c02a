# The independent Eulerian reference: pseudo-spectral rotating SWE solver,
# generation / storage / loading of the two-vortex reference solution, `kelvin reference`.
add_library(kelvin_reference STATIC
  spectral_swe.cpp
  reference_data.cpp
  reference_cli.cpp
)
target_include_directories(kelvin_reference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kelvin_reference PUBLIC kelvin_solver PRIVATE CLI11::CLI11)
