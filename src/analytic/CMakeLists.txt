find_package(Qhull REQUIRED)
add_library(concal_analytic
  rheology.cpp
  vane.cpp
  reiner_riwlin.cpp
  slump.cpp
  arrest.cpp
  thin_layer.cpp
  files.cpp
  hertz.cpp
  rigid_body.cpp
  stokes_drag.cpp
  pipe_flow.cpp
  stone.cpp
  toml_text.cpp)
target_include_directories(concal_analytic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(concal_analytic PUBLIC fmt::fmt PkgConfig::TOMLPP PRIVATE Eigen3::Eigen Qhull::qhullstatic_r concal_warnings)
