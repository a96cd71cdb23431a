file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
add_executable(jointrig_bench ${BENCH_SOURCES})
target_link_libraries(jointrig_bench PRIVATE jointrig::daemon jointrig::rigs jointrig::rt_core
                                             benchmark::benchmark_main jointrig::warnings)
target_compile_definitions(jointrig_bench PRIVATE JOINTRIG_SOURCE_DIR_PATH="${PROJECT_SOURCE_DIR}")

# The real-time loop's wake-up latency, run by scripts/bench-latency next to cyclictest.
add_executable(jointrig_rt_latency rt_latency_main.cpp)
target_link_libraries(jointrig_rt_latency PRIVATE jointrig::rt_core CLI11::CLI11
                                                  jointrig::warnings)

# The store's read latency beside a busy writer (one writer, pooled readers under WAL).
add_executable(jointrig_store_read_latency store_read_latency_main.cpp)
target_link_libraries(jointrig_store_read_latency PRIVATE jointrig::db jointrig::warnings)

# The CAN rig's per-tick I/O time over the socket pair (rigs/README.md, "Bus budget").
add_executable(jointrig_can_io can_io_main.cpp)
target_link_libraries(jointrig_can_io PRIVATE jointrig::rigs jointrig::warnings)

# The CAN rig's loop (RtLoop on a paced RtThread, the emulated CAN rig): wake-up latency and tick
# time, run by scripts/bench-can-latency next to cyclictest.
add_executable(jointrig_can_latency can_latency_main.cpp)
target_link_libraries(jointrig_can_latency PRIVATE jointrig::rigs jointrig::rt_core CLI11::CLI11
                                                   jointrig::warnings)
