cmake_minimum_required(VERSION 3.25)
project(jointrig VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(JOINTRIG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(JOINTRIG_BUILD_TESTS "Build unit tests" ON)
option(JOINTRIG_BUILD_BENCHMARKS "Build Google Benchmarks" ON)
set(JOINTRIG_TEST_SET "all" CACHE STRING "Tests to build: all, or threads (threads_tests only)")
option(JOINTRIG_BUILD_FUZZERS "Build the libFuzzer targets (tests/fuzz; clang only)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.81 REQUIRED CONFIG COMPONENTS json url)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(SQLiteCpp REQUIRED)
find_package(Threads REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS CXX)  # the samples' HDF5 export (libhdf5-dev)
find_package(OpenSSL REQUIRED)  # libcrypto: SHA-256 of access tokens; libssl: the CLI client's https

# Warnings as errors for project code only (third-party headers are SYSTEM includes).
add_library(jointrig_warnings INTERFACE)
target_compile_options(jointrig_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)
add_library(jointrig::warnings ALIAS jointrig_warnings)

if(JOINTRIG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer: every library is instrumented for coverage (fuzzer-no-link); only the fuzz targets
# link the fuzzer's main (-fsanitize=fuzzer, tests/fuzz/CMakeLists.txt).
if(JOINTRIG_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "JOINTRIG_BUILD_FUZZERS needs clang (cmake --preset fuzz)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The git revision is stored with every run; fall back to the project version outside git.
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE JOINTRIG_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT JOINTRIG_GIT_REVISION)
  set(JOINTRIG_GIT_REVISION "unknown")
endif()

# jointrig_embed_text(<target> <input file> <header path relative to the generated folder> <name>)
# embeds a text file into a target as a std::string_view constant.
function(jointrig_embed_text target input header name)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/generated/${header})
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out} -DNAME=${name}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    DEPENDS ${input} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    COMMENT "Embedding ${header}")
  target_sources(${target} PRIVATE ${out})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
endfunction()

add_subdirectory(rt_core)
add_subdirectory(rigs)
add_subdirectory(web)
add_subdirectory(daemon)
add_subdirectory(db)

if(JOINTRIG_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(JOINTRIG_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
