# rigs: rig profiles (profile/), the simulated rig (sim/), and the factory that builds a Rig of
# the configured kind (rig_factory.*).
file(GLOB RIG_PROFILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/profiles/*.toml)
set(BUILTIN_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/rigs/builtin_profiles.hpp)
add_custom_command(
  OUTPUT ${BUILTIN_HEADER}
  COMMAND ${CMAKE_COMMAND} -DPROFILE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/profiles
          -DOUTPUT=${BUILTIN_HEADER} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_profiles.cmake
  DEPENDS ${RIG_PROFILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_profiles.cmake
  COMMENT "Embedding rig profiles")

file(GLOB_RECURSE RIGS_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(rigs ${RIGS_SOURCES} ${BUILTIN_HEADER})
add_library(jointrig::rigs ALIAS rigs)
target_include_directories(rigs PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(rigs PUBLIC jointrig::rt_core tomlplusplus::tomlplusplus
                      PRIVATE jointrig::warnings)
