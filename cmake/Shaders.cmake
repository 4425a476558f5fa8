# Compile every shaders/*.comp with glslc, validate it with spirv-val and embed the SPIR-V in the library.
# No shader file is read at run time: src/gpu/shader_registry.cpp looks kernels up by name in the
# generated table.
find_program(GLSLC glslc REQUIRED)
find_program(SPIRV_VAL spirv-val REQUIRED)

function(ratbody_embed_shaders out_sources)
  file(GLOB shaders CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.comp)
  file(GLOB includes CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/shaders/*.glsl)
  set(gen ${CMAKE_BINARY_DIR}/shaders)
  file(MAKE_DIRECTORY ${gen})
  set(sources "")
  set(entries "")
  set(decls "")
  foreach(src ${shaders})
    get_filename_component(name ${src} NAME_WE)
    set(spv ${gen}/${name}.spv)
    set(cpp ${gen}/${name}.spv.cpp)
    add_custom_command(
      OUTPUT ${cpp}
      COMMAND ${GLSLC} --target-env=vulkan1.1 -O -I ${CMAKE_SOURCE_DIR}/shaders -o ${spv} ${src}
      COMMAND ${SPIRV_VAL} --target-env vulkan1.1 ${spv}
      COMMAND ${CMAKE_COMMAND} -DSPV=${spv} -DOUT=${cpp} -DNAME=${name} -P ${CMAKE_SOURCE_DIR}/cmake/EmbedSpirv.cmake
      DEPENDS ${src} ${includes} ${CMAKE_SOURCE_DIR}/cmake/EmbedSpirv.cmake
      COMMENT "Shader ${name}.comp -> SPIR-V (validated, embedded)"
      VERBATIM)
    list(APPEND sources ${cpp})
    string(APPEND decls "extern const std::uint32_t spv_${name}[]; extern const std::size_t spv_${name}_words;\n")
    string(APPEND entries "  {\"${name}\", {spv_${name}, spv_${name}_words}},\n")
  endforeach()
  set(RATBODY_SHADER_DECLS "${decls}")
  set(RATBODY_SHADER_ENTRIES "${entries}")
  configure_file(${CMAKE_SOURCE_DIR}/cmake/shader_table.cpp.in ${gen}/shader_table.cpp @ONLY)
  list(APPEND sources ${gen}/shader_table.cpp)
  set(${out_sources} ${sources} PARENT_SCOPE)
endfunction()
