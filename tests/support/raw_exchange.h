#pragma once

// Raw bytes to a server on the loopback interface, for the tests that look at
// the HTTP front end below the client (malformed requests, pipelining,
// limits). Header-only: the unit and the integration tests share it.

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <chrono>
#include <string>

namespace utcell::testing {

/// What came back on one raw connection.
struct RawExchange {
  std::string response;
  /// The server closed the connection (false: the deadline passed first).
  bool closed_by_server = false;
  std::chrono::steady_clock::duration elapsed{};
};

/// Connects to 127.0.0.1:port, writes `bytes` (a write error is not
/// fatal: the server may close before it has read everything, e.g. a 413),
/// then reads all that comes back until the server closes or `deadline`
/// passes. Throws boost::system::system_error when it cannot connect.
inline RawExchange SendRaw(
    unsigned short port, const std::string& bytes,
    std::chrono::milliseconds deadline = std::chrono::seconds(10)) {
  boost::asio::io_context ioc;
  boost::beast::tcp_stream s(ioc);
  RawExchange out;
  const auto start = std::chrono::steady_clock::now();
  s.connect({boost::asio::ip::make_address("127.0.0.1"), port});
  s.expires_after(deadline);
  boost::beast::error_code ec;
  boost::asio::write(s, boost::asio::buffer(bytes), ec);
  char buf[8192];
  while (true) {
    const std::size_t n = s.read_some(boost::asio::buffer(buf), ec);
    if (ec) {
      out.closed_by_server = ec != boost::beast::error::timeout;
      break;
    }
    out.response.append(buf, n);
  }
  out.elapsed = std::chrono::steady_clock::now() - start;
  return out;
}

}  // namespace utcell::testing
