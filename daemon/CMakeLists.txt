# daemon: plans and their validation, the scheduler, the recorder, configuration, the wiring,
# and the two executables.
set(DAEMON_LIB_SOURCES cli.cpp cli_analyze.cpp cli_design.cpp cli_spec.cpp)
add_library(daemon ${DAEMON_LIB_SOURCES})
target_include_directories(daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(daemon PUBLIC rigs rt_core CLI11::CLI11 Boost::json PRIVATE jointrig_warnings)

add_executable(jointrig jointrig_main.cpp)
target_link_libraries(jointrig PRIVATE daemon jointrig_warnings)
