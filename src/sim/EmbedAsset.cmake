# cmake -DIN=file -DOUT=out.cpp -DNAME=ident -P EmbedAsset.cmake: writes a file's bytes as a C++ array, so the
# library carries its assets and reads nothing from a path at run time.
file(READ ${IN} hex HEX)
string(LENGTH "${hex}" nhex)
math(EXPR nbytes "${nhex} / 2")
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
file(WRITE ${OUT} "// Generated from ${IN} by src/sim/EmbedAsset.cmake. Do not edit.\n#include <cstddef>\n#include <cstdint>\nnamespace ratbody::sim::embedded {\nextern const std::uint8_t ${NAME}[] = {${bytes}0x00};\nextern const std::size_t ${NAME}_size = ${nbytes};\n}\n")
