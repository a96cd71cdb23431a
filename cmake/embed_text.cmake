# Writes a header that holds one text file as a std::string_view constant (run at build time):
#   cmake -DINPUT=file -DOUTPUT=header -DNAME=kConstant -P embed_text.cmake
file(READ "${INPUT}" text)
set(body "#pragma once\n// Generated from ${INPUT} by cmake/embed_text.cmake.\n#include <string_view>\nnamespace jointrig {\ninline constexpr std::string_view ${NAME} = R\"jointrig_embed(${text})jointrig_embed\";\n}  // namespace jointrig\n")
file(WRITE "${OUTPUT}.tmp" "${body}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
