target_link_libraries(${name} PRIVATE Vulkan::Vulkan)
