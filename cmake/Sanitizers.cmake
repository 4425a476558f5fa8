# RATBODY_SANITIZE: build everything (library, CLI, tests) under a sanitizer, for `make test-asan` / `make test-tsan`.
#   address: AddressSanitizer + UndefinedBehaviorSanitizer, halting on the first report of either.
#   thread:  ThreadSanitizer (the thread pool, the Vulkan recorder's submissions).
# Flags are added to every target of this tree, so the shared library and the executables that load it agree.
# Lavapipe, the Vulkan loader and the validation layer are not instrumented; tests/sanitizers/ holds the
# suppressions scoped to them (see docs/reliability.md).
set(RATBODY_SANITIZE "" CACHE STRING "Sanitizer build: '' (none), 'address' (ASan+UBSan) or 'thread' (TSan)")
set_property(CACHE RATBODY_SANITIZE PROPERTY STRINGS "" address thread)

if(RATBODY_SANITIZE STREQUAL "address")
  set(_ratbody_san -fsanitize=address,undefined -fno-sanitize-recover=all)
elseif(RATBODY_SANITIZE STREQUAL "thread")
  set(_ratbody_san -fsanitize=thread)
elseif(NOT RATBODY_SANITIZE STREQUAL "")
  message(FATAL_ERROR "RATBODY_SANITIZE must be '', 'address' or 'thread', not '${RATBODY_SANITIZE}'")
endif()

if(DEFINED _ratbody_san)
  # Frame pointers for the reports' stacks.
  add_compile_options(${_ratbody_san} -fno-omit-frame-pointer)
  add_link_options(${_ratbody_san})
  message(STATUS "ratbody: sanitizer build (${RATBODY_SANITIZE}): ${_ratbody_san}")
endif()
