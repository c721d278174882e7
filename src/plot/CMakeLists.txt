add_library(concal_plot render.cpp)
target_include_directories(concal_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(concal_plot
  PUBLIC concal_analytic
  PRIVATE PkgConfig::PLPLOT fmt::fmt concal_warnings)
