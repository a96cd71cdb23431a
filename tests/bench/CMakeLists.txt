file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
add_executable(jointrig_bench ${BENCH_SOURCES})
target_link_libraries(jointrig_bench PRIVATE rigs rt_core benchmark::benchmark_main jointrig_warnings)
