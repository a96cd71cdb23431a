# daemon: everything above rt_core and rigs, in four libraries whose folders show the boundaries.
#   daemon_core  plan/ (plans, their schema, design and analysis documents), engine/ (the loop's
#                owner, runs, the recorder), scheduler/, results/ (run records), config/ and
#                access/ (tokens), acceptance/ (the joint acceptance battery): what both
#                executables share. No web server.
#   cli          cli/: the commands of `jointrig` (and jointrigd's token subcommands). It links
#                daemon_core only, so the command line carries no HTTP server.
#   service      service/: the LabApi over the scheduler and the store, and jointrigd's wiring of
#                the loop, the store and the web server (web/).
file(GLOB DAEMON_CORE_SOURCES CONFIGURE_DEPENDS plan/*.cpp engine/*.cpp scheduler/*.cpp
     results/*.cpp config/*.cpp access/*.cpp acceptance/*.cpp acceptance/tests/*.cpp)
add_library(daemon_core ${DAEMON_CORE_SOURCES})
add_library(jointrig::daemon_core ALIAS daemon_core)
target_include_directories(daemon_core PUBLIC ${PROJECT_SOURCE_DIR})
jointrig_embed_text(daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/plan/plan_schema.json
                    daemon/plan_schema_embedded.hpp kPlanSchemaJson)
jointrig_embed_text(daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/acceptance/report_schema.json
                    daemon/acceptance_report_schema_embedded.hpp kAcceptanceReportSchemaJson)
target_link_libraries(daemon_core PUBLIC jointrig::rigs jointrig::rt_core jointrig::db
                                         jointrig::web_base CLI11::CLI11 Boost::json spdlog::spdlog
                      PRIVATE OpenSSL::Crypto HDF5::HDF5 jointrig::warnings)

file(GLOB CLI_SOURCES CONFIGURE_DEPENDS cli/*.cpp)
list(FILTER CLI_SOURCES EXCLUDE REGEX "_main\\.cpp$")
add_library(cli ${CLI_SOURCES})
add_library(jointrig::cli ALIAS cli)
target_link_libraries(cli PUBLIC jointrig::daemon_core Boost::url PRIVATE OpenSSL::SSL OpenSSL::Crypto jointrig::warnings)

file(GLOB SERVICE_SOURCES CONFIGURE_DEPENDS service/*.cpp)
list(FILTER SERVICE_SOURCES EXCLUDE REGEX "_main\\.cpp$")
add_library(service ${SERVICE_SOURCES})
add_library(jointrig::service ALIAS service)
target_link_libraries(service PUBLIC jointrig::daemon_core jointrig::web PRIVATE jointrig::warnings)

# Everything of daemon/, for the tests.
add_library(daemon INTERFACE)
add_library(jointrig::daemon ALIAS daemon)
target_link_libraries(daemon INTERFACE jointrig::service jointrig::cli)

add_executable(jointrig cli/jointrig_main.cpp)
target_link_libraries(jointrig PRIVATE jointrig::cli jointrig::warnings)
target_compile_definitions(jointrig PRIVATE JOINTRIG_VERSION="${PROJECT_VERSION}+${JOINTRIG_GIT_REVISION}")

add_executable(jointrigd service/jointrigd_main.cpp)
target_link_libraries(jointrigd PRIVATE jointrig::service jointrig::cli jointrig::warnings)
target_compile_definitions(jointrigd PRIVATE JOINTRIG_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
                                             JOINTRIG_RECIPES_DIR="${PROJECT_SOURCE_DIR}/rigs/recipes"
                                             JOINTRIG_VERSION="${PROJECT_VERSION}+${JOINTRIG_GIT_REVISION}")

# cmake --install: the two programs, and the profiles and example plans (the builtin profiles are
# also compiled in; these are the files to copy and edit). The dashboard: web/CMakeLists.txt.
install(TARGETS jointrig jointrigd RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/rigs/profiles ${PROJECT_SOURCE_DIR}/rigs/plans
                  ${PROJECT_SOURCE_DIR}/rigs/recipes DESTINATION share/jointrig)
