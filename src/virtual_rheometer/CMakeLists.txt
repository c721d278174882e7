add_library(concal_virtual_rheometer STATIC verification.cpp)
target_include_directories(concal_virtual_rheometer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(concal_virtual_rheometer
  PUBLIC concal_solver concal_analytic
  PRIVATE fmt::fmt concal_warnings)
