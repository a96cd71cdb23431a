# rt_core: the value types and the Rig interface (core/), linear systems (linear/), the blocks of
# the dissertation (blocks/), their gain design (design/), the controllers composed of them
# (controllers/), the linear analysis (analysis/), the real-time loop and what runs in it (loop/),
# and what is computed from a finished record (experiment/, which loop/ never includes).
# Eigen and header-only Boost only: nothing here may reach JSON, SQLite, Beast or a logger.
file(GLOB_RECURSE RT_CORE_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(rt_core ${RT_CORE_SOURCES})
add_library(jointrig::rt_core ALIAS rt_core)
target_include_directories(rt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rt_core PUBLIC Eigen3::Eigen Boost::headers Threads::Threads
                      PRIVATE jointrig::warnings)
