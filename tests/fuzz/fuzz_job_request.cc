// libFuzzer target: JSON request decoding and validation through the router —
// POST /api/v1/jobs (the plan, through_transmission and diagnostic modes'
// validate functions, the scan decoding and the size estimate), POST
// /api/v1/parts (shapes, materials, defects), and the synchronous engine
// endpoints. Input: one selector byte, then the body. Selector letters (seeds
// use them): j jobs, p parts, t postprocess JSON, c postprocess CSV,
// r robot calibration, w workpiece calibration, l weld plan; any other byte
// picks by its value. Placeholders @BOX@, @PLATE@, @TUBE@, @WELD@, @JOB@ become
// the fixtures' ids. The oracle: no 5xx, every error problem+json.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"

namespace {

struct Endpoint {
  char letter;
  const char* target;
  const char* content_type;
};

constexpr Endpoint kEndpoints[] = {
    {'j', "/api/v1/jobs", "application/json"},
    {'p', "/api/v1/parts", "application/json"},
    {'t', "/api/v1/trajectories/postprocess", "application/json"},
    {'c', "/api/v1/trajectories/postprocess", "text/csv"},
    {'r', "/api/v1/calibrations/robots", "application/json"},
    {'w', "/api/v1/calibrations/workpiece", "application/json"},
    {'l', "/api/v1/welds/plan", "application/json"},
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  auto& api = utcell::fuzz::FuzzApi::Instance();
  const Endpoint* endpoint = nullptr;
  for (const auto& e : kEndpoints) {
    if (e.letter == static_cast<char>(data[0])) endpoint = &e;
  }
  if (!endpoint) endpoint = &kEndpoints[data[0] % std::size(kEndpoints)];
  std::string body(reinterpret_cast<const char*>(data + 1), size - 1);
  utcell::api::Response r =
      api.Call("POST", endpoint->target, api.Substitute(std::move(body)),
               endpoint->content_type);
  utcell::fuzz::CheckResponse(r);
  return 0;
}
