# The SPH-DEM solver. Kernels are CONCAL_HD functions in headers (include/concal/solver/stages);
# cpu/ runs them through the OpenMP parallel_for. CUDA code lives only in cuda/*.cu, built as its
# own static library.
find_package(OpenMP REQUIRED COMPONENTS CXX)

add_library(concal_solver STATIC
  cpu/neighbours.cpp
  cpu/scene.cpp
  cpu/scene_schema.cpp
  cpu/simulation.cpp
  cpu/run_loop.cpp
  cpu/checkpoint.cpp
  cpu/engine.cpp
  cpu/dem.cpp)
target_include_directories(concal_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(concal_solver
  PUBLIC concal_analytic
  PRIVATE OpenMP::OpenMP_CXX fmt::fmt PkgConfig::TOMLPP concal_warnings)

if(CONCAL_HAVE_CUDA)
  add_library(concal_solver_cuda STATIC cuda/device_query.cu cuda/rheology_check.cu cuda/engine.cu
    cuda/dem.cu)
  target_include_directories(concal_solver_cuda PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(concal_solver_cuda PUBLIC concal_analytic)
  # The stage lambdas run on the device (exec.hpp's CONCAL_LAMBDA); the resource report goes to the
  # build log (docs/performance.md, "Where the time goes").
  target_compile_options(concal_solver_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda --expt-relaxed-constexpr -Xptxas=-v>)
  # Division and square root to within 2 ulp instead of IEEE-rounded (nvcc --prec-div=false
  # --prec-sqrt=false; pow, exp and denormals untouched): the pair terms hold several of each, each
  # a multi-instruction sequence when rounded exactly (docs/performance.md).
  option(CONCAL_CUDA_FAST_DIVISION "CUDA: division and sqrt within 2 ulp (not IEEE-rounded)" OFF)
  if(CONCAL_CUDA_FAST_DIVISION)
    target_compile_options(concal_solver_cuda PRIVATE
      $<$<COMPILE_LANGUAGE:CUDA>:--prec-div=false --prec-sqrt=false>)
  endif()
  target_link_libraries(concal_solver_cuda PUBLIC CUDA::cudart_static)
  set_target_properties(concal_solver_cuda PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(concal_solver PUBLIC concal_solver_cuda)
else()
  target_sources(concal_solver PRIVATE device_none.cpp)
endif()
