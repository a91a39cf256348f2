// pdeanim tools — plan and partial files (`pdeanim plan`, `encode --plan`, `join`): a
// .pdeanim whose metadata has a "plan" object, the encoder options its ranges use
// (codec/plan.h has what the files hold).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "format/encoded.h"
#include "format/status.h"

namespace pdeanim::cli {

// Reads a plan or a partial: a valid .pdeanim whose metadata has "plan" (else
// InvalidArgument saying what the file is). *settings gets that object.
Status readPlanFile(const std::string& path, Encoded* plan, nlohmann::json* settings = nullptr);

}  // namespace pdeanim::cli
