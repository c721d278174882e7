add_library(concal_fit
  raw_log.cpp
  plateaus.cpp
  model_fit.cpp
  fit_result.cpp
  vane_geometry_file.cpp
  calibration.cpp)
target_include_directories(concal_fit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(concal_fit
  PUBLIC concal_analytic
  PRIVATE Ceres::ceres NLopt::nlopt Eigen3::Eigen Boost::headers fmt::fmt nlohmann_json::nlohmann_json PkgConfig::TOMLPP
          concal_warnings)
# GCC 12 reports -Warray-bounds inside ceres::Jet's fixed-size storage when Jets are inlined into
# the residual functors: a known false positive of that compiler, silenced for this file only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(model_fit.cpp PROPERTIES COMPILE_OPTIONS "-Wno-array-bounds")
endif()
