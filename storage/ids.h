#pragma once

// Opaque identifiers, list cursors and content hashes.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace utcell::storage {

/// A new opaque record id: 16 lower-case hex characters (64 bits) from the
/// operating system's random source (std::random_device). Thread-safe.
std::string NewId();

/// Encodes a row's sequence number (> 0) as an opaque list cursor.
std::string EncodeCursor(std::int64_t seq);

/// The sequence number in a cursor made by EncodeCursor; nullopt for anything
/// else (a client-supplied cursor is untrusted input).
std::optional<std::int64_t> DecodeCursor(std::string_view cursor);

/// The 64-bit content hash behind ContentEtag: XXH3 (libxxhash, seed 0),
/// over bytes given in pieces (the same as over their concatenation). It
/// replaced FNV-1a, which took 1.3 ns a byte (0.19 s for the tube's 144 MB
/// trajectory on the job thread). Not copyable.
class ContentHash {
 public:
  ContentHash();
  ~ContentHash();
  ContentHash(const ContentHash&) = delete;
  ContentHash& operator=(const ContentHash&) = delete;
  void Update(std::span<const std::byte> piece);
  std::uint64_t Digest() const;

 private:
  void* state_;  // XXH3_state_t
};

/// ContentHash of the bytes at once.
std::uint64_t ContentHash64(std::span<const std::byte> data);

/// A strong HTTP entity-tag for the content, quotes included:
/// "\"<16 hex of ContentHash64>-<size in hex>\"". Artifacts stored before
/// the hash changed keep the tags they were stored with.
std::string ContentEtag(std::span<const std::byte> data);
/// ContentEtag of bytes whose ContentHash is `hash` and whose size is `size`.
std::string ContentEtag(std::uint64_t hash, std::uint64_t size);

}  // namespace utcell::storage
