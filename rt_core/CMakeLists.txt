# rt_core: blocks, controllers, gain design, linear analysis, the tick and the value types.
# Eigen and header-only Boost only: nothing here may reach JSON, SQLite, Beast or a logger.
file(GLOB RT_CORE_SOURCES CONFIGURE_DEPENDS *.cpp controllers/*.cpp analysis/*.cpp)
add_library(rt_core ${RT_CORE_SOURCES})
add_library(jointrig::rt_core ALIAS rt_core)
target_include_directories(rt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rt_core PUBLIC Eigen3::Eigen Boost::headers Threads::Threads
                      PRIVATE jointrig::warnings)
