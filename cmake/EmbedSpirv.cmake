# cmake -DSPV=in.spv -DOUT=out.cpp -DNAME=name -P EmbedSpirv.cmake: writes the SPIR-V words as a C++ array.
file(READ ${SPV} hex HEX)
string(LENGTH "${hex}" nhex)
math(EXPR rem "${nhex} % 8")
if(NOT rem EQUAL 0)
  message(FATAL_ERROR "${SPV}: size is not a multiple of 4 bytes")
endif()
# SPIR-V is little-endian on disk; regroup each 4 bytes into one 0x-word.
string(REGEX REPLACE "([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])([0-9a-f][0-9a-f])" "0x\\4\\3\\2\\1u," words "${hex}")
math(EXPR nwords "${nhex} / 8")
file(WRITE ${OUT} "// Generated from ${NAME}.comp by cmake/EmbedSpirv.cmake. Do not edit.\n#include <cstddef>\n#include <cstdint>\nnamespace ratbody::gpu::embedded {\nextern const std::uint32_t spv_${NAME}[] = {${words}};\nextern const std::size_t spv_${NAME}_words = ${nwords};\n}\n")
