# daemon: plans and their validation, the scheduler, the recorder, configuration, the wiring,
# and the two executables.
set(DAEMON_LIB_SOURCES cli.cpp cli_design.cpp config.cpp recorder.cpp run_records.cpp
                       scheduler.cpp)
add_library(daemon ${DAEMON_LIB_SOURCES})
target_include_directories(daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(daemon PUBLIC rigs rt_core db CLI11::CLI11 Boost::json spdlog::spdlog
                      PRIVATE jointrig_warnings)

add_executable(jointrig jointrig_main.cpp)
target_link_libraries(jointrig PRIVATE daemon jointrig_warnings)

add_executable(jointrigd jointrigd_main.cpp)
target_link_libraries(jointrigd PRIVATE daemon jointrig_warnings)
