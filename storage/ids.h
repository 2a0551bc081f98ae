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

/// 64-bit FNV-1a hash of the bytes.
inline constexpr std::uint64_t kFnv1a64Offset = 0xcbf29ce484222325ULL;
/// `hash` continued over `data` (from kFnv1a64Offset: the hash of the
/// bytes; in pieces, the same as over their concatenation).
std::uint64_t Fnv1a64(std::span<const std::byte> data,
                      std::uint64_t hash = kFnv1a64Offset);

/// A strong HTTP entity-tag for the content, quotes included:
/// "\"<16 hex of FNV-1a>-<size in hex>\"".
std::string ContentEtag(std::span<const std::byte> data);
/// ContentEtag of bytes whose Fnv1a64 is `hash` and whose size is `size`.
std::string ContentEtag(std::uint64_t hash, std::uint64_t size);

}  // namespace utcell::storage
