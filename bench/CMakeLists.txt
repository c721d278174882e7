# Benchmarks: built with the project, never registered as tests. Results go to docs/performance.md.
add_executable(fit_bench fit_bench.cpp)
target_link_libraries(fit_bench PRIVATE concal_fit concal_warnings)
target_compile_definitions(fit_bench PRIVATE CONCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(sph_bench sph_bench.cpp)
find_package(Threads REQUIRED)
target_link_libraries(sph_bench PRIVATE concal_solver concal_warnings Threads::Threads)

add_executable(viscosity_study viscosity_study.cpp)
target_link_libraries(viscosity_study PRIVATE concal_virtual_rheometer concal_warnings)
