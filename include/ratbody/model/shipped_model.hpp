// The pretrained model shipped with ratbody (issue 19): assets/models/ratbody-sim-rat10.safetensors, embedded
// into the library so a lab predicts with no training and no file to find. Its card, assets/models/MODEL_CARD.md,
// says what it was trained on, the command that remakes it and its measured errors.
#pragma once
#include <memory>
#include <string>

#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

// The shipped model's name as the card and `predict` give it ("ratbody-sim-rat10").
std::string shipped_model_name();

// The shipped model, loaded onto `be` (as load_checkpoint loads a file).
std::unique_ptr<RatBodyFormer> load_shipped_model(Backend& be);

}  // namespace ratbody::model
