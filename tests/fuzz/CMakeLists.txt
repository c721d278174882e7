# One fuzz target per reader (fuzz_target.hpp). Every build has their replay tests, which feed
# the seed corpus and tests/fuzz/regressions (every crash a fuzz run found) through the reader;
# with CONCAL_FUZZ=ON (clang) they are also built as libFuzzer targets, which scripts/fuzz.sh runs.
set(seeds ${PROJECT_SOURCE_DIR}/tests/bad_inputs ${CMAKE_CURRENT_SOURCE_DIR}/seeds
    ${CMAKE_CURRENT_SOURCE_DIR}/regressions)
set(concal_fuzz_targets
    "raw_log:concal_fit:data/logs"
    "point_table:concal_fit:data/logs"
    "vane_geometry:concal_fit:data/geometry"
    "fit_result:concal_fit:"
    "calibration_cache:concal_fit:"
    "scene:concal_solver:data/scenes"
    "checkpoint:concal_solver:"
    "grading:concal_virtual_rheometer:data/aggregates")
foreach(entry IN LISTS concal_fuzz_targets)
  string(REPLACE ":" ";" fields "${entry}")
  list(GET fields 0 target)
  list(GET fields 1 library)
  list(GET fields 2 data)
  set(target_seeds ${seeds})
  if(data)
    list(APPEND target_seeds ${PROJECT_SOURCE_DIR}/${data})
  endif()
  add_executable(replay_${target} fuzz_${target}.cpp replay_main.cpp)
  target_link_libraries(replay_${target} PRIVATE ${library} concal_warnings)
  add_test(NAME FuzzReplay.${target} COMMAND replay_${target} ${target_seeds})
  set_tests_properties(FuzzReplay.${target} PROPERTIES LABELS unit)
  if(CONCAL_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE ${library} concal_warnings)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
