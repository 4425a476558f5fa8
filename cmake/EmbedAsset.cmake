# cmake -DIN=file -DOUT=out.cpp -DNAME=ident -DNAMESPACE=ns -P EmbedAsset.cmake: writes a file's bytes as a C++
# array `ns::NAME` (and `ns::NAME_size`), so the library carries its assets and reads nothing from a path at run time.
file(READ ${IN} hex HEX)
string(LENGTH "${hex}" nhex)
math(EXPR nbytes "${nhex} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
file(WRITE ${OUT} "// Generated from ${IN} by cmake/EmbedAsset.cmake. Do not edit.\n#include <cstddef>\n#include <cstdint>\nnamespace ${NAMESPACE} {\nextern const std::uint8_t ${NAME}[] = {${bytes}0x00};\nextern const std::size_t ${NAME}_size = ${nbytes};\n}\n")
