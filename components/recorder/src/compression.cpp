#include "compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <cstring>
#include <stdexcept>

namespace alma::recorder::mcap {

Compression CompressionFromName(const std::string& name) {
  if (name.empty() || name == "none") return Compression::kNone;
  if (name == "zstd") return Compression::kZstd;
  if (name == "lz4") return Compression::kLz4;
  throw std::invalid_argument("unknown compression '" + name + "': expected one of none, zstd, lz4");
}

const char* CompressionName(Compression c) {
  switch (c) {
    case Compression::kNone: return "";
    case Compression::kZstd: return "zstd";
    case Compression::kLz4: return "lz4";
  }
  return "";
}

namespace detail {

void Compress(Compression c, int zstd_level, const std::vector<uint8_t>& in, std::vector<uint8_t>& out) {
  switch (c) {
    case Compression::kNone:
      out.assign(in.begin(), in.end());
      return;
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(in.size()));
      const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), zstd_level);
      if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs;
      std::memset(&prefs, 0, sizeof(prefs));
      prefs.frameInfo.contentSize = in.size();
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const size_t n = LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) throw std::runtime_error(std::string("lz4 compression failed: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return;
    }
  }
}

bool Decompress(const std::string& compression, const uint8_t* in, size_t in_size, uint64_t uncompressed_size,
                std::vector<uint8_t>& out, std::string& error) {
  constexpr uint64_t kMaxChunk = 256ull << 20;  // refuse absurd sizes from damaged files before allocating
  if (uncompressed_size > kMaxChunk) {
    error = "chunk uncompressed size " + std::to_string(uncompressed_size) + " exceeds the 256 MiB limit";
    return false;
  }
  if (compression.empty()) {
    if (in_size != uncompressed_size) {
      error = "uncompressed chunk: records length " + std::to_string(in_size) + " != uncompressed size " +
              std::to_string(uncompressed_size);
      return false;
    }
    out.assign(in, in + in_size);
    return true;
  }
  out.resize(static_cast<size_t>(uncompressed_size));
  if (compression == "zstd") {
    const size_t n = ZSTD_decompress(out.data(), out.size(), in, in_size);
    if (ZSTD_isError(n)) {
      error = std::string("zstd: ") + ZSTD_getErrorName(n);
      return false;
    }
    if (n != uncompressed_size) {
      error = "zstd: decompressed " + std::to_string(n) + " bytes, expected " + std::to_string(uncompressed_size);
      return false;
    }
    return true;
  }
  if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) {
      error = "lz4: cannot create a decompression context";
      return false;
    }
    size_t produced = 0, consumed = 0;
    bool ok = true;
    while (consumed < in_size) {
      size_t dst = out.size() - produced, src = in_size - consumed;
      const size_t r = LZ4F_decompress(ctx, out.data() + produced, &dst, in + consumed, &src, nullptr);
      if (LZ4F_isError(r)) {
        error = std::string("lz4: ") + LZ4F_getErrorName(r);
        ok = false;
        break;
      }
      produced += dst;
      consumed += src;
      if (r == 0) break;  // frame complete
      if (dst == 0 && src == 0) {
        error = "lz4: frame does not fit the declared uncompressed size";
        ok = false;
        break;
      }
    }
    LZ4F_freeDecompressionContext(ctx);
    if (ok && produced != uncompressed_size) {
      error = "lz4: decompressed " + std::to_string(produced) + " bytes, expected " +
              std::to_string(uncompressed_size);
      ok = false;
    }
    return ok;
  }
  error = "unsupported chunk compression '" + compression + "'";
  return false;
}

}  // namespace detail
}  // namespace alma::recorder::mcap
