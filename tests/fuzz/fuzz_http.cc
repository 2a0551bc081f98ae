// libFuzzer target: the HTTP request path up to the handlers, as the server's
// sessions run it (server/http_server.cc): the Beast request parser with the
// server's header limit and a body limit, the request-target split into path
// and query (api::ParseTarget), then the router. The input is the raw bytes a
// client sends on one connection; up to four pipelined requests are handled.
// Placeholders @BOX@, @PLATE@, @TUBE@, @WELD@, @JOB@ in the target and body
// become the fixtures' ids (after parsing, so Content-Length stays right).
// Oracle: no 5xx, every error problem+json (fuzz_support.h).
#include <boost/asio/buffer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cstddef>
#include <cstdint>
#include <string>

#include "api/http.h"
#include "fuzz_support.h"
#include "server/config.h"

namespace {

namespace beast = boost::beast;
namespace http = beast::http;

constexpr size_t kBodyLimit = size_t{1} << 20;  // a small --max-body-bytes
constexpr int kMaxRequests = 4;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto& api = utcell::fuzz::FuzzApi::Instance();
  static const utcell::server::Config config;
  size_t used = 0;
  for (int n = 0; n < kMaxRequests && used < size; ++n) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(static_cast<std::uint32_t>(config.max_header_bytes));
    parser.body_limit(kBodyLimit);
    parser.eager(true);
    beast::error_code ec;
    while (used < size && !parser.is_done()) {
      size_t consumed =
          parser.put(boost::asio::buffer(data + used, size - used), ec);
      used += consumed;
      if (ec || consumed == 0) break;
    }
    if (ec == http::error::need_more || (!ec && !parser.is_done())) {
      // The connection ends here: what the server sees at end of stream.
      ec = {};
      parser.put_eof(ec);
    }
    if (ec || !parser.is_done()) return 0;  // the server answers 4xx and closes

    http::request<http::string_body> msg = parser.release();
    utcell::api::Request request;
    request.method = std::string(msg.method_string());
    request.target = api.Substitute(std::string(msg.target()));
    for (const auto& field : msg) {
      request.headers.insert_or_assign(std::string(field.name_string()),
                                       std::string(field.value()));
    }
    request.body = api.Substitute(std::move(msg.body()));
    if (!utcell::api::ParseTarget(request.target, request.path,
                                  request.query)) {
      continue;  // 400 "the request target is malformed"
    }
    utcell::api::Response response = api.Dispatch(request);
    utcell::fuzz::CheckResponse(response);
    if (response.stream) {
      // An event stream: poll it once, as the session does when it starts.
      std::string out;
      response.stream->Poll(out);
    }
    if (!msg.keep_alive()) break;
  }
  return 0;
}
