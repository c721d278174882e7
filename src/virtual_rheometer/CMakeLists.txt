# The built-in slump scene is data/scenes/slump.toml itself, embedded at configure time.
file(READ ${PROJECT_SOURCE_DIR}/data/scenes/slump.toml CONCAL_SLUMP_TOML)
configure_file(slump_scene.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/slump_scene.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/data/scenes/slump.toml)

add_library(concal_virtual_rheometer STATIC verification.cpp slump.cpp slump_validation.cpp)
target_include_directories(concal_virtual_rheometer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
find_package(Threads REQUIRED)
target_link_libraries(concal_virtual_rheometer
  PUBLIC concal_solver concal_analytic
  PRIVATE fmt::fmt concal_warnings Threads::Threads)
