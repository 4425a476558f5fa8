file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
target_sources(ratbody PRIVATE ${sources})
# kernels_ref/vmath.cpp calls glibc's vector math functions (libmvec, part of libc6).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_link_libraries(ratbody PRIVATE mvec)
endif()
