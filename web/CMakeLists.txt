# web: HTTP, WebSocket and the dashboard. Reaches the scheduler and the store only through
# interfaces that the daemon implements.
# web_base: what the rest of the project uses without the server (JSON text, roles and the
# authentication interface); no Beast.
add_library(web_base json_text.cpp auth.cpp)
add_library(jointrig::web_base ALIAS web_base)
target_include_directories(web_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(web_base PUBLIC Boost::json PRIVATE jointrig::warnings)

file(GLOB WEB_SOURCES CONFIGURE_DEPENDS *.cpp)
list(REMOVE_ITEM WEB_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/json_text.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/auth.cpp)
add_library(web ${WEB_SOURCES})
add_library(jointrig::web ALIAS web)
target_include_directories(web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(web PUBLIC jointrig::web_base Boost::headers Boost::json Boost::url
                                 Threads::Threads spdlog::spdlog OpenSSL::SSL OpenSSL::Crypto
                      PRIVATE jointrig::warnings)
jointrig_embed_text(web ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json web/openapi_embedded.hpp kOpenApiJson)

# The example plans (rigs/plans/*.json), served by GET /api/v1/plans/examples for the dashboard's
# "load an example plan": one document {"plans": [{"file", "plan"}]}, remade when a plan changes.
file(GLOB JOINTRIG_EXAMPLE_PLANS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/rigs/plans/*.json)
list(SORT JOINTRIG_EXAMPLE_PLANS)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${JOINTRIG_EXAMPLE_PLANS})
set(examples_json "{\"plans\": [")
set(sep "")
foreach(plan_file IN LISTS JOINTRIG_EXAMPLE_PLANS)
  get_filename_component(plan_name ${plan_file} NAME)
  file(READ ${plan_file} plan_text)
  string(APPEND examples_json "${sep}\n{\"file\": \"${plan_name}\", \"plan\": ${plan_text}}")
  set(sep ",")
endforeach()
string(APPEND examples_json "\n]}\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/example_plans.json.tmp "${examples_json}")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/example_plans.json.tmp
     ${CMAKE_CURRENT_BINARY_DIR}/example_plans.json ONLY_IF_DIFFERENT)
jointrig_embed_text(web ${CMAKE_CURRENT_BINARY_DIR}/example_plans.json web/example_plans_embedded.hpp
                    kExamplePlansJson)

# The dashboard's files (web/web_assets.hpp): every file of static/ and the vendored uPlot that
# index.html and js/plots.js load, one path a line relative to the web folder; jointrigd refuses
# to start when one is missing. Remade when a file is added to or removed from static/.
file(GLOB_RECURSE JOINTRIG_WEB_STATIC CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/static/*)
list(SORT JOINTRIG_WEB_STATIC)
set(JOINTRIG_WEB_VENDOR node_modules/uplot/dist/uPlot.esm.js node_modules/uplot/dist/uPlot.min.css)
list(JOIN JOINTRIG_WEB_STATIC "\n" assets_text)
list(JOIN JOINTRIG_WEB_VENDOR "\n" vendor_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt.tmp "${assets_text}\n${vendor_text}\n")
file(COPY_FILE ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt.tmp
     ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt ONLY_IF_DIFFERENT)
jointrig_embed_text(web ${CMAKE_CURRENT_BINARY_DIR}/web_assets.txt web/web_assets_embedded.hpp
                    kWebAssetsList)

# cmake --install: the dashboard under share/jointrig/web, where an installed jointrigd finds it
# (<exe>/../share/jointrig/web). The vendored files must be there (cd web && npm ci).
install(DIRECTORY static/ DESTINATION share/jointrig/web/static)
install(FILES ${JOINTRIG_WEB_VENDOR} DESTINATION share/jointrig/web/node_modules/uplot/dist)
install(FILES node_modules/uplot/LICENSE DESTINATION share/jointrig/web/node_modules/uplot
        OPTIONAL)
