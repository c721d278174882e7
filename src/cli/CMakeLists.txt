# What the commands print and draw (tables, JSON, figures), a library of its own so that the
# tests check the figures against the results they are built from.
add_library(concal_cli_output STATIC plots.cpp report.cpp html_report.cpp)
target_include_directories(concal_cli_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(concal_cli_output PUBLIC CONCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(concal_cli_output
  PUBLIC concal_fit concal_plot concal_virtual_rheometer concal_solver concal_analytic
         nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt concal_warnings)

add_executable(concal
  main.cpp
  commands.cpp
  simulate_commands.cpp slump_command.cpp validate_slump_command.cpp calibrate_command.cpp
  vane_command.cpp pump_command.cpp report_command.cpp
  options.cpp)
target_link_libraries(concal PRIVATE
  concal_cli_output concal_fit concal_plot concal_virtual_rheometer concal_analytic concal_solver
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json PkgConfig::TOMLPP concal_warnings)
