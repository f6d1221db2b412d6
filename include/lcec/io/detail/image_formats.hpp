#pragma once
/// \file
/// The image formats lcec reads, recognised by their first bytes, and the checks that run
/// before a file reaches a decoder (internal to lcec/io):
///  - PNG and JPEG go to stb_image, PNG only after its chunk lengths are checked against the
///    file, JPEG only after its marker segments are walked and every Huffman table is
///    checked (stb_image 2.27 writes past its tables for a DHT segment of more than 256
///    codes);
///  - binary PGM / PPM (P5 / P6, 8 and 16 bit) are read here: stb's PNM path reads past
///    its buffer for 16-bit files.
/// Every other format stb knows (BMP, TGA, PSD, GIF, HDR, PIC) is refused, so rarely used
/// decoders never see untrusted files.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"

namespace lcec::detail {

enum class ImageFormat { png, jpeg, pnm };

inline const char* format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::png: return "PNG";
    case ImageFormat::jpeg: return "JPEG";
    case ImageFormat::pnm: return "PGM/PPM";
  }
  return "?";
}

/// The format of an image file from its signature; FormatError naming the file otherwise.
inline ImageFormat sniff_image_format(const std::vector<std::uint8_t>& bytes, const std::string& path, const std::string& what) {
  static const std::uint8_t png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  const auto starts_with = [&](const std::uint8_t* prefix, std::size_t length) {
    if (bytes.size() < length) return false;
    for (std::size_t i = 0; i < length; ++i) {
      if (bytes[i] != prefix[i]) return false;
    }
    return true;
  };
  static const std::uint8_t jpeg_start[3] = {0xFF, 0xD8, 0xFF};
  if (starts_with(png_signature, 8)) return ImageFormat::png;
  if (starts_with(jpeg_start, 3)) return ImageFormat::jpeg;
  if (bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '5' || bytes[1] == '6')) return ImageFormat::pnm;
  std::string hint;
  if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '7') {
    hint = " (a PNM of type P" + std::string(1, static_cast<char>(bytes[1])) + "; only binary P5 / P6 are read)";
  }
  throw FormatError(what + " '" + path + "': not a PNG, JPEG or binary PGM/PPM file" + hint +
                    "; lcec reads only these image formats");
}

/// Walks a JPEG's marker segments (and over the entropy-coded data after each SOS) and
/// checks that each segment is in the file and each DHT table has class 0 or 1, slot 0..3,
/// at most 256 codes, all inside its segment. Entropy-coded data may be cut short (the
/// decoder fills the rest with zeros, within ImageLimits). Throws FormatError naming the
/// file and the byte offset.
inline void check_jpeg_segments(const std::vector<std::uint8_t>& bytes, const std::string& path, const std::string& what) {
  const auto corrupt = [&](std::size_t offset, const std::string& problem) {
    return FormatError(what + " '" + path + "': corrupt JPEG at byte " + std::to_string(offset) + ": " + problem);
  };
  const std::size_t size = bytes.size();
  std::size_t at = 2;  // after SOI
  while (at < size) {
    if (bytes[at] != 0xFF) throw corrupt(at, "expected a marker");
    while (at < size && bytes[at] == 0xFF) ++at;  // fill bytes
    // stb reads zeros past the end, so a cut segment is refused here, whatever it holds.
    if (at >= size) throw corrupt(at, "the file ends inside a marker (truncated)");
    const std::uint8_t marker = bytes[at++];
    if (marker == 0xD9) return;                                        // EOI
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // no length field
    if (at + 2 > size) throw corrupt(at, "the file ends inside a segment length (truncated)");
    const std::size_t length = (std::size_t{bytes[at]} << 8) | bytes[at + 1];
    if (length < 2) throw corrupt(at, "segment length " + std::to_string(length));
    const std::size_t end = at + length;
    if (end > size) {
      throw corrupt(at, "a segment of " + std::to_string(length) + " bytes runs past the end of the file (truncated)");
    }
    if (marker == 0xC4) {
      for (std::size_t table = at + 2; table < end;) {
        const int table_class = bytes[table] >> 4, slot = bytes[table] & 15;
        if (table_class > 1 || slot > 3) throw corrupt(table, "Huffman table class " + std::to_string(table_class) + ", slot " + std::to_string(slot));
        if (table + 17 > end) throw corrupt(table, "Huffman table header runs past its segment");
        std::size_t codes = 0;
        for (int i = 1; i <= 16; ++i) codes += bytes[table + static_cast<std::size_t>(i)];
        if (codes > 256) throw corrupt(table, "Huffman table of " + std::to_string(codes) + " codes (at most 256)");
        table += 17 + codes;
        if (table > end) throw corrupt(at, "Huffman table values run past their segment");
      }
    }
    at = end;
    if (marker == 0xDA) {  // entropy-coded data up to the next marker that is not a restart
      while (at + 1 < size && !(bytes[at] == 0xFF && bytes[at + 1] != 0x00 && !(bytes[at + 1] >= 0xD0 && bytes[at + 1] <= 0xD7))) ++at;
      if (at + 1 >= size) return;  // no EOI: truncated, the decoder reports it
    }
  }
}

/// Walks a PNG's chunks and checks that each one's length fits in the file: stb_image
/// reserves an IDAT chunk's claimed length before reading it (2 GB for a 212-byte file, found
/// by fuzz_image). Run before decoding only: a cut file still has a readable header.
inline void check_png_chunks(const std::vector<std::uint8_t>& bytes, const std::string& path, const std::string& what) {
  std::size_t at = 8;  // after the signature
  while (at + 8 <= bytes.size()) {
    const std::uint64_t length = (std::uint64_t{bytes[at]} << 24) | (std::uint64_t{bytes[at + 1]} << 16) |
                                 (std::uint64_t{bytes[at + 2]} << 8) | bytes[at + 3];
    const std::string type(reinterpret_cast<const char*>(bytes.data() + at + 4), 4);
    const std::uint64_t after = bytes.size() - at - 8;  // bytes after the length and type
    if (length + 4 > after) {  // + the CRC
      throw FormatError(what + " '" + path + "': truncated or corrupt PNG: the chunk at byte " + std::to_string(at) + " claims " +
                        std::to_string(length) + " bytes, the file has " + std::to_string(after) + " after its header");
    }
    if (type == "IEND") return;
    at += 12 + static_cast<std::size_t>(length);
  }
}

/// Header of a binary PGM (P5, 1 channel) or PPM (P6, 3 channels).
struct PnmHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
  int maxval = 0;               ///< 1..65535; > 255 means 2 bytes per sample, big-endian
  std::size_t data_offset = 0;  ///< first byte of the raster
  int bytes_per_sample() const { return maxval > 255 ? 2 : 1; }
};

/// Parses a P5 / P6 header (Netpbm: whitespace and '#' comments between the fields, one
/// whitespace byte before the raster) and checks that the raster is all there.
inline PnmHeader parse_pnm_header(const std::vector<std::uint8_t>& bytes, const std::string& path, const std::string& what) {
  const auto bad = [&](const std::string& problem) { return FormatError(what + " '" + path + "': bad PGM/PPM header: " + problem); };
  const auto is_space = [](std::uint8_t c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
  std::size_t at = 2;
  const auto read_field = [&](const char* name, long long max_value) {
    while (at < bytes.size() && (is_space(bytes[at]) || bytes[at] == '#')) {
      if (bytes[at] == '#') {
        while (at < bytes.size() && bytes[at] != '\n') ++at;
      } else {
        ++at;
      }
    }
    if (at >= bytes.size() || bytes[at] < '0' || bytes[at] > '9') throw bad(std::string("expected the ") + name + " as a decimal number");
    long long value = 0;
    while (at < bytes.size() && bytes[at] >= '0' && bytes[at] <= '9') {
      value = value * 10 + (bytes[at++] - '0');
      if (value > max_value) throw bad(std::string(name) + " above " + std::to_string(max_value));
    }
    if (value == 0) throw bad(std::string(name) + " is 0");
    return static_cast<int>(value);
  };
  PnmHeader header;
  header.channels = bytes[1] == '5' ? 1 : 3;
  header.width = read_field("width", 1LL << 24);
  header.height = read_field("height", 1LL << 24);
  header.maxval = read_field("maxval", 65535);
  if (at >= bytes.size() || !is_space(bytes[at])) throw bad("expected one whitespace byte after the maxval");
  header.data_offset = at + 1;
  const std::uint64_t needed = std::uint64_t(header.width) * std::uint64_t(header.height) * std::uint64_t(header.channels) *
                               std::uint64_t(header.bytes_per_sample());
  const std::uint64_t available = bytes.size() - header.data_offset;
  if (available < needed) {
    throw FormatError(what + " '" + path + "': truncated PGM/PPM: " + std::to_string(header.width) + "x" + std::to_string(header.height) +
                      " needs " + std::to_string(needed) + " bytes of pixels, the file has " + std::to_string(available));
  }
  return header;
}

/// Sample i of a PNM raster (all there: parse_pnm_header checked), checked against maxval.
inline std::uint16_t pnm_sample(const std::vector<std::uint8_t>& bytes, const PnmHeader& header, std::size_t i, const std::string& path,
                                const std::string& what) {
  const std::uint8_t* raster = bytes.data() + header.data_offset;
  const std::uint16_t value = header.bytes_per_sample() == 2 ? static_cast<std::uint16_t>((raster[2 * i] << 8) | raster[2 * i + 1]) : std::uint16_t{raster[i]};
  if (value > header.maxval) {
    throw FormatError(what + " '" + path + "': PGM/PPM sample " + std::to_string(i) + " is " + std::to_string(value) + ", above the maxval " +
                      std::to_string(header.maxval));
  }
  return value;
}

}  // namespace lcec::detail
