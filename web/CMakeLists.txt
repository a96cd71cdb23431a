# web: HTTP, WebSocket and the dashboard. Reaches the scheduler and the store only through
# interfaces that the daemon implements.
file(GLOB WEB_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(web ${WEB_SOURCES})
add_library(jointrig::web ALIAS web)
target_include_directories(web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(web PUBLIC Boost::headers Boost::json Boost::url Threads::Threads
                      spdlog::spdlog PRIVATE jointrig::warnings)
jointrig_embed_text(web ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json web/openapi_embedded.hpp kOpenApiJson)
