// Instance, device choice and device creation. Headless: no surface extensions are asked for.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "gpu/device.hpp"
#include "gpu/pipeline.hpp"
#include "gpu/vk_check.hpp"

namespace ratbody::gpu {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool env_on(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

// Device preference: discrete GPU > integrated > virtual > CPU > anything else.
int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

std::string version_string(uint32_t v) {
  return std::to_string(VK_API_VERSION_MAJOR(v)) + "." + std::to_string(VK_API_VERSION_MINOR(v)) + "." +
         std::to_string(VK_API_VERSION_PATCH(v));
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* d = static_cast<detail::Device*>(user);
  std::string msg = std::string(severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error: " : "warning: ") +
                    (data->pMessage ? data->pMessage : "");
  {
    std::lock_guard lock(d->messages_mutex);
    d->messages.push_back(msg);
  }
  std::fprintf(stderr, "ratbody: Vulkan validation %s\n", msg.c_str());
  return VK_FALSE;
}

bool layer_available(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

void create_instance(detail::Device& d, bool validation) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "ratbody";
  app.pEngineName = "ratbody";
  app.apiVersion = VK_API_VERSION_1_1;

  std::vector<const char*> layers, extensions;
  VkDebugUtilsMessengerCreateInfoEXT messenger{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  if (validation) {
    if (!layer_available(kValidationLayer))
      throw GpuError("validation was asked for, but the Khronos validation layer (VK_LAYER_KHRONOS_validation, "
                     "Debian package vulkan-validationlayers) is not installed");
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    messenger.messageSeverity =
        VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messenger.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                            VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messenger.pfnUserCallback = on_debug_message;
    messenger.pUserData = &d;
  }
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pNext = validation ? &messenger : nullptr;  // also catches messages of instance creation itself
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();
  VkResult r = vkCreateInstance(&ci, nullptr, &d.instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw GpuError("no Vulkan driver found (install mesa-vulkan-drivers for the CPU device lavapipe)");
  RB_VK(r);
  if (validation) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(d.instance, "vkCreateDebugUtilsMessengerEXT"));
    if (!create) throw GpuError("vkCreateDebugUtilsMessengerEXT is not available");
    RB_VK(create(d.instance, &messenger, nullptr, &d.messenger));
    d.validation = true;
  }
}

DeviceInfo describe(VkPhysicalDevice pd, uint32_t index) {
  VkPhysicalDeviceSubgroupProperties subgroup{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties base{};
  vkGetPhysicalDeviceProperties(pd, &base);
  subgroup.pNext = base.apiVersion >= VK_API_VERSION_1_2 ? &driver : nullptr;
  VkPhysicalDeviceMaintenance3Properties maintenance3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  maintenance3.pNext = &subgroup;
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  props.pNext = &maintenance3;
  vkGetPhysicalDeviceProperties2(pd, &props);
  const VkPhysicalDeviceLimits& lim = props.properties.limits;

  DeviceInfo info;
  info.index = index;
  info.name = props.properties.deviceName;
  info.type = type_name(props.properties.deviceType);
  info.driver = base.apiVersion >= VK_API_VERSION_1_2
                    ? std::string(driver.driverName) + " " + driver.driverInfo
                    : "driver version " + std::to_string(props.properties.driverVersion);
  info.api_version = version_string(props.properties.apiVersion);
  info.subgroup_size = subgroup.subgroupSize;
  info.subgroup_shuffle = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) &&
                          (subgroup.supportedOperations & VK_SUBGROUP_FEATURE_SHUFFLE_BIT);
  info.shared_memory_bytes = lim.maxComputeSharedMemorySize;
  for (int i = 0; i < 3; ++i) {
    info.max_workgroup_size[i] = lim.maxComputeWorkGroupSize[i];
    info.max_workgroup_count[i] = lim.maxComputeWorkGroupCount[i];
  }
  info.max_workgroup_invocations = lim.maxComputeWorkGroupInvocations;
  info.max_push_constant_bytes = lim.maxPushConstantsSize;
  info.max_storage_buffer_range = lim.maxStorageBufferRange;
  info.max_memory_allocation_bytes = maintenance3.maxMemoryAllocationSize;
  info.timestamps = lim.timestampComputeAndGraphics && lim.timestampPeriod > 0;
  return info;
}

bool has_compute_queue(VkPhysicalDevice pd, uint32_t* family) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> fams(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, fams.data());
  for (uint32_t i = 0; i < n; ++i)
    if (fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT) {
      if (family) *family = i;
      return true;
    }
  return false;
}

// The requested device: an index, a name substring, or (empty) the best by type.
uint32_t choose(const std::vector<VkPhysicalDevice>& devices, const std::vector<DeviceInfo>& infos,
                std::string request) {
  if (request.empty())
    if (const char* env = std::getenv("RATBODY_DEVICE")) request = env;
  if (devices.empty()) throw GpuError("no Vulkan device found (install mesa-vulkan-drivers for lavapipe)");
  auto usable = [&](uint32_t i) { return has_compute_queue(devices[i], nullptr); };
  if (!request.empty()) {
    bool numeric = std::all_of(request.begin(), request.end(), [](unsigned char c) { return std::isdigit(c); });
    if (numeric) {
      uint32_t i = static_cast<uint32_t>(std::stoul(request));
      if (i >= devices.size())
        throw InputError("device index " + request + " requested, but only " + std::to_string(devices.size()) +
                       " Vulkan device(s) exist (see `ratbody devices`)");
      if (!usable(i)) throw GpuError("device " + request + " has no compute queue");
      return i;
    }
    for (uint32_t i = 0; i < infos.size(); ++i)
      if (lower(infos[i].name).find(lower(request)) != std::string::npos && usable(i)) return i;
    std::string names;
    for (auto& inf : infos) names += (names.empty() ? "" : ", ") + inf.name;
    throw InputError("no Vulkan device matches '" + request + "' (devices: " + names + ")");
  }
  int best = -1, best_rank = -1;
  for (uint32_t i = 0; i < devices.size(); ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(devices[i], &p);
    if (usable(i) && type_rank(p.deviceType) > best_rank) best = static_cast<int>(i), best_rank = type_rank(p.deviceType);
  }
  if (best < 0) throw GpuError("no Vulkan device with a compute queue");
  return static_cast<uint32_t>(best);
}

std::vector<VkPhysicalDevice> enumerate(VkInstance instance) {
  uint32_t n = 0;
  RB_VK(vkEnumeratePhysicalDevices(instance, &n, nullptr));
  std::vector<VkPhysicalDevice> devices(n);
  RB_VK(vkEnumeratePhysicalDevices(instance, &n, devices.data()));
  return devices;
}

void create_device(detail::Device& d) {
  float priority = 1.0f;
  VkDeviceQueueCreateInfo q{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  q.queueFamilyIndex = d.queue_family;
  q.queueCount = 1;
  q.pQueuePriorities = &priority;
  VkDeviceCreateInfo ci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  ci.queueCreateInfoCount = 1;
  ci.pQueueCreateInfos = &q;
  RB_VK(vkCreateDevice(d.physical, &ci, nullptr, &d.device));
  vkGetDeviceQueue(d.device, d.queue_family, 0, &d.queue);

  std::vector<VkDescriptorSetLayoutBinding> bindings(kMaxBindings);
  for (uint32_t i = 0; i < kMaxBindings; ++i)
    bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo sl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  sl.bindingCount = kMaxBindings;
  sl.pBindings = bindings.data();
  RB_VK(vkCreateDescriptorSetLayout(d.device, &sl, nullptr, &d.set_layout));

  VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, kPushConstantBytes};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &d.set_layout;
  pl.pushConstantRangeCount = 1;
  pl.pPushConstantRanges = &push;
  RB_VK(vkCreatePipelineLayout(d.device, &pl, nullptr, &d.pipeline_layout));

  VkCommandPoolCreateInfo cp{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  cp.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  cp.queueFamilyIndex = d.queue_family;
  RB_VK(vkCreateCommandPool(d.device, &cp, nullptr, &d.command_pool));
}

}  // namespace

namespace detail {
Device::~Device() {
  if (device) {
    vkDeviceWaitIdle(device);
    pipelines.clear();
    if (command_pool) vkDestroyCommandPool(device, command_pool, nullptr);
    if (pipeline_layout) vkDestroyPipelineLayout(device, pipeline_layout, nullptr);
    if (set_layout) vkDestroyDescriptorSetLayout(device, set_layout, nullptr);
    vkDestroyDevice(device, nullptr);
  }
  if (messenger) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance, messenger, nullptr);
  }
  if (instance) vkDestroyInstance(instance, nullptr);
}
}  // namespace detail

Context::Context(const ContextOptions& options) : d_(std::make_unique<detail::Device>()) {
  detail::Device& d = *d_;
  create_instance(d, options.validation || env_on("RATBODY_VALIDATION"));
  auto devices = enumerate(d.instance);
  std::vector<DeviceInfo> infos;
  for (uint32_t i = 0; i < devices.size(); ++i) infos.push_back(describe(devices[i], i));
  uint32_t chosen = choose(devices, infos, options.device);
  d.physical = devices[chosen];
  d.info = infos[chosen];
  d.info.chosen = true;
  has_compute_queue(d.physical, &d.queue_family);
  vkGetPhysicalDeviceProperties(d.physical, &d.properties);
  vkGetPhysicalDeviceMemoryProperties(d.physical, &d.memory);
  d.timestamp_period_ns = d.properties.limits.timestampPeriod;
  d.profiler.enabled = (options.profile || env_on("RATBODY_PROFILE")) && d.info.timestamps;
  create_device(d);
}

Context::~Context() {
  if (d_ && d_->profiler.enabled) {
    std::string r = d_->profiler.report();
    std::fflush(stdout);  // the table follows what the program printed
    if (!r.empty()) std::fprintf(stderr, "%s", r.c_str());
  }
}

const DeviceInfo& Context::device() const { return d_->info; }

std::vector<DeviceInfo> Context::list_devices(const ContextOptions& options) {
  detail::Device d;
  create_instance(d, false);
  auto devices = enumerate(d.instance);
  std::vector<DeviceInfo> infos;
  for (uint32_t i = 0; i < devices.size(); ++i) infos.push_back(describe(devices[i], i));
  if (!devices.empty()) infos[choose(devices, infos, options.device)].chosen = true;
  return infos;
}

std::vector<std::string> Context::validation_messages() const {
  std::lock_guard lock(d_->messages_mutex);
  return d_->messages;
}

void Context::clear_validation_messages() {
  std::lock_guard lock(d_->messages_mutex);
  d_->messages.clear();
}

std::string Context::profile_report() const { return d_->profiler.report(); }
bool Context::profiling() const { return d_->profiler.enabled; }

}  // namespace ratbody::gpu
