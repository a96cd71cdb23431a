# libFuzzer targets (JOINTRIG_BUILD_FUZZERS, preset "fuzz"). The ctest runs the seed corpus once,
# so that an input that once crashed and was added to the corpus stays fixed.
add_executable(plan_fuzz plan_fuzz.cpp)
target_link_libraries(plan_fuzz PRIVATE jointrig::daemon jointrig::rigs
                                        jointrig::warnings)
target_link_options(plan_fuzz PRIVATE -fsanitize=fuzzer)

add_test(NAME plan_fuzz_corpus
         COMMAND plan_fuzz -runs=0 -dict=${CMAKE_CURRENT_SOURCE_DIR}/plan.dict
                 ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(plan_fuzz_corpus PROPERTIES LABELS fuzz)

# The HTTP request path: raw bytes through Beast's parser, the request guard, to_request's query
# parsing and the router, over an in-memory LabApi (web only: no daemon, no store, no sockets).
add_executable(http_fuzz http_fuzz.cpp)
target_link_libraries(http_fuzz PRIVATE jointrig::web jointrig::warnings)
target_link_options(http_fuzz PRIVATE -fsanitize=fuzzer)

add_test(NAME http_fuzz_corpus
         COMMAND http_fuzz -runs=0 -dict=${CMAKE_CURRENT_SOURCE_DIR}/http.dict
                 ${CMAKE_CURRENT_SOURCE_DIR}/http_corpus)
set_tests_properties(http_fuzz_corpus PROPERTIES LABELS fuzz)
