#include "gpu/buffer.hpp"

#include <cstdio>
#include <string>

#include "gpu/vk_check.hpp"
#include "ratbody/error.hpp"

namespace ratbody::gpu {
namespace {

constexpr VkMemoryPropertyFlags kHostVisible = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;

// First memory type allowed by `bits` that has all of `want`; -1 if none.
int find_type(const VkPhysicalDeviceMemoryProperties& mem, uint32_t bits, VkMemoryPropertyFlags want) {
  for (uint32_t i = 0; i < mem.memoryTypeCount; ++i)
    if ((bits & (1u << i)) && (mem.memoryTypes[i].propertyFlags & want) == want) return static_cast<int>(i);
  return -1;
}

// "160.0 MiB (167772176 bytes)": the figure a user reads, and the exact one.
std::string size_words(uint64_t bytes) {
  char b[64];
  const double mib = double(bytes) / (1024.0 * 1024.0);
  if (mib >= 1024) std::snprintf(b, sizeof b, "%.2f GiB", mib / 1024);
  else std::snprintf(b, sizeof b, "%.1f MiB", mib);
  return std::string(b) + " (" + std::to_string(bytes) + " bytes)";
}

// "GPU: a buffer of A is over DEVICE's LIMIT of B (WHAT; ...)".
std::string too_large(const detail::Device& d, uint64_t bytes, const std::string& limit, uint64_t limit_bytes, const std::string& what) {
  return "GPU: a buffer of " + size_words(bytes) + " is over " + d.info.name + "'s " + limit + " of " + size_words(limit_bytes) +
         " (" + what + "; a smaller input, batch or network, or a device with a larger limit)";
}

}  // namespace

Buffer::Buffer(detail::Device& d, size_t bytes, bool host_only) : d_(d), bytes_(bytes) {
  if (bytes == 0) bytes = 4;  // Vulkan forbids empty buffers; an empty tensor still gets a valid handle
  // Over a device limit, Vulkan's behaviour is undefined (or a validation error): refuse first, naming both sizes.
  if (bytes > d.info.max_storage_buffer_range && !host_only)
    throw GpuError(too_large(d, bytes, "maxStorageBufferRange", d.info.max_storage_buffer_range, "the most one kernel can address"));
  if (d.info.max_memory_allocation_bytes > 0 && bytes > d.info.max_memory_allocation_bytes)
    throw GpuError(too_large(d, bytes, "maxMemoryAllocationSize", d.info.max_memory_allocation_bytes, "the largest single allocation"));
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
  auto give_up = [&](const std::string& why) {
    vkDestroyBuffer(d.device, buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    throw GpuError(why);
  };
  if (type < 0) give_up("no suitable Vulkan memory type for a buffer");
  const uint32_t heap = d.memory.memoryTypes[type].heapIndex;
  const uint64_t heap_size = d.memory.memoryHeaps[heap].size;
  if (d.info.max_memory_allocation_bytes > 0 && req.size > d.info.max_memory_allocation_bytes)
    give_up(too_large(d, req.size, "maxMemoryAllocationSize", d.info.max_memory_allocation_bytes, "the largest single allocation"));
  if (req.size > heap_size) give_up(too_large(d, req.size, "memory heap " + std::to_string(heap), heap_size, "all the memory of that kind"));
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = static_cast<uint32_t>(type);
  const VkResult r = vkAllocateMemory(d.device, &ai, nullptr, &memory_);
  if (r != VK_SUCCESS) {
    memory_ = VK_NULL_HANDLE;
    give_up("GPU: cannot allocate " + size_words(req.size) + " on " + d.info.name + " (vkAllocateMemory: " + result_name(r) +
            "): this process already holds " + size_words(d.heap_bytes_held[heap].load()) + " of memory heap " +
            std::to_string(heap) + ", " + size_words(heap_size) + " (a smaller input, batch or network, or a larger device)");
  }
  heap_ = heap, allocated_ = req.size;
  d.heap_bytes_held[heap] += req.size;
  RB_VK(vkBindBufferMemory(d.device, buffer_, memory_, 0));
  if ((d.memory.memoryTypes[type].propertyFlags & kHostVisible) == kHostVisible)
    RB_VK(vkMapMemory(d.device, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
}

Buffer::~Buffer() {
  if (mapped_) vkUnmapMemory(d_.device, memory_);
  if (buffer_) vkDestroyBuffer(d_.device, buffer_, nullptr);
  if (memory_) vkFreeMemory(d_.device, memory_, nullptr);
  d_.heap_bytes_held[heap_] -= allocated_;
}

}  // namespace ratbody::gpu
