# daemon: plans and their validation, the scheduler, the recorder, configuration, the wiring,
# and the two executables (every *_main.cpp is an executable, the rest is the library).
file(GLOB DAEMON_LIB_SOURCES CONFIGURE_DEPENDS *.cpp)
list(FILTER DAEMON_LIB_SOURCES EXCLUDE REGEX "_main\\.cpp$")
add_library(daemon ${DAEMON_LIB_SOURCES})
add_library(jointrig::daemon ALIAS daemon)
target_include_directories(daemon PUBLIC ${PROJECT_SOURCE_DIR})
jointrig_embed_text(daemon ${CMAKE_CURRENT_SOURCE_DIR}/plan_schema.json
                    daemon/plan_schema_embedded.hpp kPlanSchemaJson)
target_link_libraries(daemon PUBLIC jointrig::rigs jointrig::rt_core jointrig::db jointrig::web
                             CLI11::CLI11 Boost::json spdlog::spdlog
                      PRIVATE OpenSSL::SSL OpenSSL::Crypto HDF5::HDF5 jointrig::warnings)

add_executable(jointrig jointrig_main.cpp)
target_link_libraries(jointrig PRIVATE jointrig::daemon jointrig::warnings)
target_compile_definitions(jointrig PRIVATE JOINTRIG_VERSION="${PROJECT_VERSION}+${JOINTRIG_GIT_REVISION}")

add_executable(jointrigd jointrigd_main.cpp)
target_link_libraries(jointrigd PRIVATE jointrig::daemon jointrig::warnings)
target_compile_definitions(jointrigd PRIVATE JOINTRIG_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
                                             JOINTRIG_VERSION="${PROJECT_VERSION}+${JOINTRIG_GIT_REVISION}")
