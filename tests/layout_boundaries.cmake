# The folder boundaries of README.md's layout table, held by a test (ctest -R layout_boundaries):
#   - what runs in the tick (rt_core/core, loop, blocks, controllers) includes no file of
#     rt_core/experiment, rt_core/analysis, rigs, db, web or daemon;
#   - nothing in rt_core includes rigs, db, web or daemon;
#   - the command line (daemon/cli) and the daemon's shared core include no web server header,
#     only web_base (web/json_text.hpp, web/auth.hpp), and never daemon/service.
# Run as: cmake -DSOURCE_DIR=<repo> -P tests/layout_boundaries.cmake
set(violations "")

function(forbid folders pattern why)
  foreach(folder ${folders})
    file(GLOB_RECURSE sources "${SOURCE_DIR}/${folder}/*.hpp" "${SOURCE_DIR}/${folder}/*.cpp")
    foreach(source ${sources})
      file(STRINGS "${source}" lines REGEX "^#include \"${pattern}")
      foreach(line ${lines})
        file(RELATIVE_PATH rel "${SOURCE_DIR}" "${source}")
        list(APPEND violations "${rel}: ${line} (${why})")
      endforeach()
    endforeach()
  endforeach()
  set(violations "${violations}" PARENT_SCOPE)
endfunction()

set(tick rt_core/core rt_core/loop rt_core/blocks rt_core/controllers)
forbid("${tick}" "rt_core/(experiment|analysis)/" "the tick never includes offline code")
forbid("rt_core" "(rigs|db|web|daemon)/" "rt_core depends on nothing above it")
set(no_server daemon/cli daemon/plan daemon/engine daemon/scheduler daemon/results daemon/config
              daemon/access daemon/acceptance)
forbid("${no_server}" "web/(server|router|http_session|websocket_session|api_routes|broadcaster|request_guard|static_files|sample_stream|lab_api)"
       "only web_base outside daemon/service")
forbid("${no_server}" "daemon/service/" "daemon/service is the top")

if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "layout boundaries broken:\n  ${text}")
endif()
message(STATUS "layout boundaries hold")
