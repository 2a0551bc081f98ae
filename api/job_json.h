#pragma once

#include <nlohmann/json.hpp>

#include "storage/job_repository.h"

namespace utcell::api {

/// The job resource of shared/API.md: id, mode, state, progress, error,
/// timestamps and links to its sub-resources.
nlohmann::json JobJson(const storage::JobRecord& job);

}  // namespace utcell::api
