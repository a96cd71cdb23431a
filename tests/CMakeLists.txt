include(GoogleTest)

file(GLOB TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(test_support STATIC ${TEST_SUPPORT_SOURCES})
target_include_directories(test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(test_support PUBLIC jointrig::rt_core Boost::headers
                      PRIVATE jointrig::warnings)
add_library(jointrig::test_support ALIAS test_support)

# One test executable per project folder; tests/<folder>/**/*_test.cpp (the sub-folders mirror the
# project's). Every test is labelled with
# its folder (ctest -L daemon; the tsan preset runs the rt_core and daemon labels). Tests that run
# paced in real time (a paced RtThread, a jointrigd with --pace realtime) carry "Paced" in their
# name (suite or test) and are labelled slow as well: ctest -LE slow leaves them out. (The labels
# are set by a script that ctest reads after the discovered tests: gtest_discover_tests cannot
# give a test two labels in CMake 3.25.)
function(jointrig_test_suite name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} jointrig::test_support GTest::gtest_main
                                        GTest::gmock jointrig::warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_LIST ${name}_TESTS
                       PROPERTIES LABELS ${folder}
                                  ENVIRONMENT "JOINTRIG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  set(labels ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  file(WRITE ${labels}
       "foreach(test IN LISTS ${name}_TESTS)\n"
       "  if(test MATCHES \"Paced\")\n"
       "    set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${folder};slow\")\n"
       "  endif()\n"
       "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels})
endfunction()

# JOINTRIG_TEST_SET=threads (the tsan preset) builds only threads_tests: the tests of what
# crosses threads (the loop and its thread, the SPSC queues, the timing statistics, the
# supervisor's signals, the engine, the scheduler, the recorder, and the daemon's processes), so
# that ThreadSanitizer runs where races can be, not over the whole numerical core again.
if(JOINTRIG_TEST_SET STREQUAL "threads")
  set(sources)
  foreach(f rt_core/loop/rt_loop rt_core/loop/rt_thread rt_core/loop/spsc
            rt_core/loop/timing_stats rt_core/loop/supervisor daemon/engine/engine
            daemon/scheduler/scheduler daemon/engine/recorder daemon/service/jointrigd)
    list(APPEND sources ${CMAKE_CURRENT_SOURCE_DIR}/${f}_test.cpp)
  endforeach()
  add_executable(threads_tests ${sources})
  target_link_libraries(threads_tests PRIVATE jointrig::daemon jointrig::rigs
                                              jointrig::test_support GTest::gtest_main
                                              GTest::gmock jointrig::warnings)
  target_compile_definitions(threads_tests PRIVATE JOINTRIG_CLI_PATH="$<TARGET_FILE:jointrig>"
                                                   JOINTRIGD_PATH="$<TARGET_FILE:jointrigd>"
                                                   JOINTRIG_SOURCE_DIR_PATH="${PROJECT_SOURCE_DIR}")
  add_dependencies(threads_tests jointrig jointrigd)
  gtest_discover_tests(threads_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS threads
                                  ENVIRONMENT "JOINTRIG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  return()
endif()

jointrig_test_suite(rt_core_tests rt_core jointrig::rt_core jointrig::rigs)
jointrig_test_suite(rigs_tests rigs jointrig::rigs)
jointrig_test_suite(db_tests db jointrig::db)
jointrig_test_suite(daemon_tests daemon jointrig::daemon)
jointrig_test_suite(web_tests web jointrig::web)
target_compile_definitions(daemon_tests PRIVATE
                           JOINTRIG_CLI_PATH="$<TARGET_FILE:jointrig>")
add_dependencies(daemon_tests jointrig jointrigd)
target_compile_definitions(daemon_tests PRIVATE JOINTRIGD_PATH="$<TARGET_FILE:jointrigd>"
                                                JOINTRIG_SOURCE_DIR_PATH="${PROJECT_SOURCE_DIR}")

# The dissertation's claims on the simulated rig, end to end: slow, labelled (ctest -L slow).
file(GLOB CLAIMS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/claims/*_test.cpp)
add_executable(claims_tests ${CLAIMS_SOURCES})
target_link_libraries(claims_tests PRIVATE jointrig::daemon jointrig::rigs jointrig::test_support
                                           GTest::gtest_main jointrig::warnings)
gtest_discover_tests(claims_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS slow ENVIRONMENT "JOINTRIG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

if(JOINTRIG_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# The folder boundaries of README.md's layout table (what the tick may include; the CLI without
# the web server).
add_test(NAME layout_boundaries
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/layout_boundaries.cmake)
set_tests_properties(layout_boundaries PROPERTIES LABELS rt_core)

# cmake --install into a temporary prefix; the installed jointrigd serves the installed dashboard
# without --web-dir and refuses a dashboard with a missing file (needs web/node_modules: npm ci).
add_test(NAME install_serves_dashboard
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_serves_dashboard PROPERTIES LABELS daemon)
