# db: the SQLite store (SQLiteCpp). Knows experiments, runs and samples; nothing of HTTP, and
# nothing of rt_core: its records are plain values.
file(GLOB DB_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(db ${DB_SOURCES})
add_library(jointrig::db ALIAS db)
target_include_directories(db PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(db PUBLIC SQLiteCpp Threads::Threads PRIVATE jointrig::warnings)
