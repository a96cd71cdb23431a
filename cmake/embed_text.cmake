# Writes a header that holds one text file as a std::string_view constant (run at build time):
#   cmake -DINPUT=file -DOUTPUT=header -DNAME=kConstant -P embed_text.cmake
# The text is a char array of its bytes, not a string literal: literals longer than 65536
# characters are beyond what C++ compilers must support (clang-tidy's overlength-strings), and
# openapi.json is past that.
file(READ "${INPUT}" hex HEX)
# Bytes as '\xNN' character literals (valid for UTF-8 bytes above 0x7f too).
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," bytes "${hex}")
set(body "#pragma once\n// Generated from ${INPUT} by cmake/embed_text.cmake.\n#include <string_view>\nnamespace jointrig {\n// NOLINTNEXTLINE(cppcoreguidelines-avoid-c-arrays,hicpp-avoid-c-arrays,modernize-avoid-c-arrays)\ninline constexpr char ${NAME}_bytes[] = {\n${bytes}0};\ninline constexpr std::string_view ${NAME}{${NAME}_bytes, sizeof(${NAME}_bytes) - 1};\n}  // namespace jointrig\n")
file(WRITE "${OUTPUT}.tmp" "${body}")
file(COPY_FILE "${OUTPUT}.tmp" "${OUTPUT}" ONLY_IF_DIFFERENT)
