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
std::uint64_t Fnv1a64(std::span<const std::byte> data);

/// A strong HTTP entity-tag for the content, quotes included:
/// "\"<16 hex of FNV-1a>-<size in hex>\"".
std::string ContentEtag(std::span<const std::byte> data);

}  // namespace utcell::storage
