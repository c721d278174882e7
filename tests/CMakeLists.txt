find_package(GTest REQUIRED)
include(GoogleTest)

# concal_add_test(NAME LABEL sources... [LIBS libs...]): one GoogleTest executable whose cases are
# registered with CTest one by one, labelled unit / validation / cli / gpu.
function(concal_add_test name label)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main concal_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    CONCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CONCAL_BINARY="$<TARGET_FILE:concal>")
  # ctest runs tests side by side; one OpenMP thread each avoids oversubscribing the cores
  # (spinning OpenMP threads slow down tenfold when they share a core).
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} ENVIRONMENT "OMP_NUM_THREADS=1"
                       DISCOVERY_TIMEOUT 60)
endfunction()

concal_add_test(test_analytic unit
  test_rheology.cpp test_vane.cpp test_reiner_riwlin.cpp test_slump_theory.cpp test_arrest.cpp
  test_thin_layer.cpp test_hertz.cpp test_pipe_flow.cpp test_stokes_drag.cpp test_stone.cpp
  LIBS concal_analytic Ceres::ceres)

concal_add_test(test_fit validation
  test_raw_log.cpp test_plateaus.cpp test_fit.cpp
  LIBS concal_fit Boost::headers nlohmann_json::nlohmann_json)

find_package(pugixml REQUIRED)
concal_add_test(test_plot unit test_plot.cpp LIBS concal_cli_output pugixml::pugixml)

concal_add_test(test_cli cli test_cli.cpp test_bad_inputs.cpp
  LIBS nlohmann_json::nlohmann_json PkgConfig::TOMLPP pugixml::pugixml)
# The report's screenshot from the headless browser is kept here after a test run.
target_compile_definitions(test_cli PRIVATE CONCAL_ARTEFACT_DIR="${CMAKE_BINARY_DIR}/test-artefacts")
add_dependencies(test_cli concal)

concal_add_test(test_device gpu test_device.cpp LIBS concal_solver)

concal_add_test(test_bodies unit test_bodies.cpp test_scene_schema.cpp test_run_loop.cpp test_walls.cpp
  LIBS concal_solver)

concal_add_test(test_dem validation test_dem.cpp LIBS concal_solver)

concal_add_test(test_solver validation test_solver.cpp LIBS concal_virtual_rheometer concal_solver)

concal_add_test(test_slump validation test_slump.cpp test_slump_validation.cpp test_slump_spec.cpp
  test_grading.cpp
  LIBS concal_virtual_rheometer concal_solver concal_fit)

concal_add_test(test_virtual_vane validation test_virtual_vane.cpp
  LIBS concal_virtual_rheometer concal_solver concal_fit)

concal_add_test(test_pump validation test_pump.cpp LIBS concal_virtual_rheometer concal_solver)

concal_add_test(test_calibration validation test_calibration.cpp
  LIBS concal_virtual_rheometer concal_fit concal_solver)

add_subdirectory(fuzz)
