#pragma once
// Private: chunk compression (zstd and lz4 frame format from Debian's libzstd and liblz4).
#include "alma/recorder/mcap.hpp"

#include <string>
#include <vector>

namespace alma::recorder::mcap::detail {

/// Compresses `in` into `out` (resized). Throws std::runtime_error on a library error.
void Compress(Compression c, int zstd_level, const std::vector<uint8_t>& in, std::vector<uint8_t>& out);
/// Decompresses exactly `uncompressed_size` bytes; false (with `error`) on any mismatch or library error.
bool Decompress(const std::string& compression, const uint8_t* in, size_t in_size, uint64_t uncompressed_size,
                std::vector<uint8_t>& out, std::string& error);

}  // namespace alma::recorder::mcap::detail
