#include "storage/ids.h"

#include <xxhash.h>

#include <cstdint>
#include <cstdio>
#include <new>
#include <random>

namespace utcell::storage {
namespace {

// Cursors carry this prefix so that a cursor from another list or a typo is
// recognised as foreign rather than read as a number.
constexpr std::string_view kCursorPrefix = "c1.";

}  // namespace

std::string NewId() {
  thread_local std::random_device device;
  const std::uint64_t hi = device();
  const std::uint64_t lo = device();
  const std::uint64_t value = (hi << 32) ^ lo;
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx",
                static_cast<unsigned long long>(value));
  return buffer;
}

std::string EncodeCursor(std::int64_t seq) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%llx",
                static_cast<unsigned long long>(seq));
  return std::string(kCursorPrefix) + buffer;
}

std::optional<std::int64_t> DecodeCursor(std::string_view cursor) {
  if (cursor.substr(0, kCursorPrefix.size()) != kCursorPrefix) {
    return std::nullopt;
  }
  std::string_view digits = cursor.substr(kCursorPrefix.size());
  if (digits.empty() || digits.size() > 16) return std::nullopt;
  std::int64_t value = 0;
  for (char c : digits) {
    int digit;
    if (c >= '0' && c <= '9') {
      digit = c - '0';
    } else if (c >= 'a' && c <= 'f') {
      digit = c - 'a' + 10;
    } else {
      return std::nullopt;
    }
    if (value > (INT64_MAX >> 4)) return std::nullopt;
    value = value * 16 + digit;
  }
  if (value <= 0) return std::nullopt;
  return value;
}

ContentHash::ContentHash() : state_(XXH3_createState()) {
  if (state_ == nullptr ||
      XXH3_64bits_reset(static_cast<XXH3_state_t*>(state_)) != XXH_OK) {
    XXH3_freeState(static_cast<XXH3_state_t*>(state_));
    throw std::bad_alloc();
  }
}

ContentHash::~ContentHash() {
  XXH3_freeState(static_cast<XXH3_state_t*>(state_));
}

void ContentHash::Update(std::span<const std::byte> piece) {
  if (piece.empty()) return;
  XXH3_64bits_update(static_cast<XXH3_state_t*>(state_), piece.data(),
                     piece.size());
}

std::uint64_t ContentHash::Digest() const {
  return XXH3_64bits_digest(static_cast<const XXH3_state_t*>(state_));
}

std::uint64_t ContentHash64(std::span<const std::byte> data) {
  return XXH3_64bits(data.data(), data.size());
}

std::string ContentEtag(std::uint64_t hash, std::uint64_t size) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "\"%016llx-%llx\"",
                static_cast<unsigned long long>(hash),
                static_cast<unsigned long long>(size));
  return buffer;
}

std::string ContentEtag(std::span<const std::byte> data) {
  return ContentEtag(ContentHash64(data), data.size());
}

}  // namespace utcell::storage
