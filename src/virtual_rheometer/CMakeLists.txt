# The built-in slump, vane and pump scenes and the column-collapse verification case are the files in
# data/scenes/ themselves, embedded at configure time.
file(READ ${PROJECT_SOURCE_DIR}/data/scenes/slump.toml CONCAL_SLUMP_TOML)
file(READ ${PROJECT_SOURCE_DIR}/data/scenes/column_collapse_2d.toml CONCAL_COLUMN_COLLAPSE_TOML)
file(READ ${PROJECT_SOURCE_DIR}/data/scenes/vane.toml CONCAL_VANE_TOML)
file(READ ${PROJECT_SOURCE_DIR}/data/scenes/pump.toml CONCAL_PUMP_TOML)
configure_file(embedded_scenes.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_scenes.hpp
               @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/data/scenes/slump.toml
             ${PROJECT_SOURCE_DIR}/data/scenes/column_collapse_2d.toml
             ${PROJECT_SOURCE_DIR}/data/scenes/vane.toml
             ${PROJECT_SOURCE_DIR}/data/scenes/pump.toml)

add_library(concal_virtual_rheometer STATIC verification.cpp law_choice.cpp slump.cpp slump_spec.cpp
            slump_validation.cpp slump_calibration.cpp vane.cpp pump.cpp scene_run.cpp dem_cases.cpp
            aggregate_grading.cpp)
target_include_directories(concal_virtual_rheometer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
find_package(Threads REQUIRED)
target_link_libraries(concal_virtual_rheometer
  PUBLIC concal_solver concal_fit concal_analytic
  PRIVATE fmt::fmt concal_warnings Threads::Threads PkgConfig::TOMLPP)
