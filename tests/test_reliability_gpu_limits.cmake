# Builds gpu::Buffer against the device directly (the internal gpu/ headers use Vulkan types).
target_link_libraries(${name} PRIVATE Vulkan::Vulkan)
