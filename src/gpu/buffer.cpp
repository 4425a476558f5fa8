#include "gpu/buffer.hpp"

#include "gpu/vk_check.hpp"

namespace ratbody::gpu {
namespace {

constexpr VkMemoryPropertyFlags kHostVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;

// First memory type allowed by `bits` that has all of `want`; -1 if none.
int find_type(const VkPhysicalDeviceMemoryProperties& mem, uint32_t bits, VkMemoryPropertyFlags want) {
  for (uint32_t i = 0; i < mem.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (mem.memoryTypes[i].propertyFlags & want) == want) return static_cast<int>(i);
  return -1;
}

}  // namespace

Buffer::Buffer(detail::Device& d, size_t bytes, bool host_only) : d_(d), bytes_(bytes) {
  if (bytes == 0) bytes = 4;  // Vulkan forbids empty buffers; an empty tensor still gets a valid handle
  if (bytes > d.info.max_storage_buffer_range && !host_only)
    throw GpuError("buffer of " + std::to_string(bytes) + " bytes exceeds the device's maxStorageBufferRange (" +
                   std::to_string(d.info.max_storage_buffer_range) + ")");
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = bytes;
  ci.usage = VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
             (host_only ? 0 : VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  RB_VK(vkCreateBuffer(d.device, &ci, nullptr, &buffer_));

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(d.device, buffer_, &req);
  // Device buffers: device-local memory that the host can map and cache (CPU devices, integrated GPUs),
  // else plain device-local. Staging buffers: host-visible, cached when possible for fast reads back.
  int type = -1;
  if (host_only) {
    type = find_type(d.memory, req.memoryTypeBits, kHostVisible | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    if (type < 0) type = find_type(d.memory, req.memoryTypeBits, kHostVisible);
  } else {
    type = find_type(d.memory, req.memoryTypeBits,
                     VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | kHostVisible | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    if (type < 0) type = find_type(d.memory, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (type < 0) type = find_type(d.memory, req.memoryTypeBits, 0);
  }
  if (type < 0) {
    vkDestroyBuffer(d.device, buffer_, nullptr);
    throw GpuError("no suitable Vulkan memory type for a buffer");
  }
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = static_cast<uint32_t>(type);
  VkResult r = vkAllocateMemory(d.device, &ai, nullptr, &memory_);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(d.device, buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    check(r, ("vkAllocateMemory(" + std::to_string(req.size) + " bytes)").c_str());
  }
  RB_VK(vkBindBufferMemory(d.device, buffer_, memory_, 0));
  if ((d.memory.memoryTypes[type].propertyFlags & kHostVisible) == kHostVisible)
    RB_VK(vkMapMemory(d.device, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
}

Buffer::~Buffer() {
  if (mapped_) vkUnmapMemory(d_.device, memory_);
  if (buffer_) vkDestroyBuffer(d_.device, buffer_, nullptr);
  if (memory_) vkFreeMemory(d_.device, memory_, nullptr);
}

}  // namespace ratbody::gpu
