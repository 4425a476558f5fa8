// The shipped model (include/ratbody/model/shipped_model.hpp).
#include "ratbody/model/shipped_model.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ratbody/io/safetensors.hpp"
#include "ratbody/model/checkpoint.hpp"

namespace ratbody::model {
namespace embedded {
extern const std::uint8_t shipped_model[];
extern const std::size_t shipped_model_size;
}  // namespace embedded

std::string shipped_model_name() { return "ratbody-sim-rat10"; }

std::unique_ptr<RatBodyFormer> load_shipped_model(Backend& be) {
  const std::string_view bytes(reinterpret_cast<const char*>(embedded::shipped_model), embedded::shipped_model_size);
  const std::string name = "the shipped model (assets/models/" + shipped_model_name() + ".safetensors)";
  return load_checkpoint(io::parse_safetensors(bytes, name), name, be);
}

}  // namespace ratbody::model
