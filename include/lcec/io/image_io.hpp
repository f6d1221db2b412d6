#pragma once
/// \file
/// Image files: PNG, JPEG and binary PGM / PPM (P5 / P6, 8 and 16 bit) in; PNG out.
///
/// PNG and JPEG are decoded by Debian's libstb-dev, whose libstb.so holds the compiled
/// stb_image and stb_image_write; this header only includes their declarations (it must not
/// define STB_IMAGE_IMPLEMENTATION). PGM / PPM are read by lcec itself. Files are recognised
/// by their first bytes, not their names; no other format reaches a decoder (see
/// io/detail/image_formats.hpp for why). Link `lcec::io`.
///
/// Limits (ImageLimits, checked from the header before any pixel is allocated): at most
/// 2^27 pixels, and for PNG / JPEG at most 2048 decoded bytes per file byte. Deflate cannot
/// expand more than 1032:1 and a baseline JPEG about 768:1, so a file claiming more holds
/// mostly missing pixels, which the decoders would fill with zeros.
///
/// Errors, each naming the file:
///  - missing, a directory or unreadable                  -> IoError;
///  - not PNG / JPEG / PGM / PPM, truncated, corrupt, wrong bit depth, above the limits
///                                                        -> FormatError with the reason;
///  - empty image or unsupported channel count to write   -> InvalidArgument;
///  - bad ImageLimits                                     -> InvalidArgument;
///  - cannot create or write the output file              -> IoError.
///
/// Threads: the calls keep no state of their own. stb's failure reason is thread-local in
/// Debian's build and is read right after the failing call; stb's global flip flags are
/// never changed here, so images come out top row first unless a caller flips them.

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <stb_image.h>
#include <stb_image_write.h>

#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/image_formats.hpp"

namespace lcec {

/// Size and layout of an image file, from its header only.
struct ImageInfo {
  int width = 0;             ///< pixels
  int height = 0;            ///< pixels
  int channels = 0;          ///< as stored: 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
  int bits_per_channel = 8;  ///< 8, or 16 for 16-bit PNG / PGM / PPM files
};

/// What the readers decode, checked from a file's header before any pixel is allocated.
struct ImageLimits {
  /// Largest width x height (2^27: e.g. 16384 x 8192; 400 MB as RGB).
  std::int64_t max_pixels = std::int64_t{1} << 27;
  /// Largest ratio of decoded bytes to file bytes for PNG and JPEG (see the file comment).
  double max_expansion = 2048.0;
};

namespace detail {

/// Frees a buffer that stb_image allocated.
struct StbiFree {
  void operator()(void* pixels) const noexcept { stbi_image_free(pixels); }
};

/// stb's text for the last failure on this thread (never null).
inline std::string stb_reason() {
  const char* reason = stbi_failure_reason();
  return reason != nullptr ? std::string(reason) : std::string("no reason given");
}

inline FormatError not_an_image(const std::string& what, const std::string& path) {
  return FormatError(what + " '" + path + "': not a decodable image, or truncated or corrupt (stb_image: " + stb_reason() + ")");
}

/// An image file's bytes with its format and header, checked as far as a header can be.
struct ImageFile {
  std::vector<std::uint8_t> bytes;
  ImageFormat format = ImageFormat::png;
  ImageInfo info;
  PnmHeader pnm;  ///< PGM / PPM only
  int length() const { return static_cast<int>(bytes.size()); }
};

/// Reads and recognises an image file. Throws IoError (missing, unreadable) or FormatError
/// (empty, over 2 GiB, not a format lcec reads, a corrupt JPEG table, a bad PNM header).
inline ImageFile open_image_file(const std::string& path, const std::string& what) {
  ImageFile file;
  file.bytes = read_file_bytes(path, what);
  if (file.bytes.empty()) throw FormatError(what + " '" + path + "': the file is empty, not an image");
  if (file.bytes.size() > static_cast<std::size_t>(INT_MAX)) {
    throw FormatError(what + " '" + path + "': the file is larger than 2 GiB, more than stb_image can decode");
  }
  file.format = sniff_image_format(file.bytes, path, what);
  if (file.format == ImageFormat::pnm) {
    file.pnm = parse_pnm_header(file.bytes, path, what);
    file.info = ImageInfo{file.pnm.width, file.pnm.height, file.pnm.channels, 8 * file.pnm.bytes_per_sample()};
    return file;
  }
  // stbi_info already reads a JPEG's tables, so they are checked first.
  if (file.format == ImageFormat::jpeg) check_jpeg_segments(file.bytes, path, what);
  ImageInfo& info = file.info;
  if (stbi_info_from_memory(file.bytes.data(), file.length(), &info.width, &info.height, &info.channels) == 0) throw not_an_image(what, path);
  info.bits_per_channel = stbi_is_16_bit_from_memory(file.bytes.data(), file.length()) != 0 ? 16 : 8;
  return file;
}

/// The checks before decoding: throws FormatError when the header asks for more than
/// `limits` allow or a PNG chunk runs past the end of the file (InvalidArgument for limits
/// that are not usable).
inline void check_before_decoding(const ImageFile& file, const ImageLimits& limits, const std::string& path, const std::string& what) {
  if (!(limits.max_pixels >= 1) || !(limits.max_expansion > 0.0) || !std::isfinite(limits.max_expansion)) {
    throw InvalidArgument(what + " '" + path + "': ImageLimits need max_pixels >= 1 and a finite max_expansion > 0, got " +
                          std::to_string(limits.max_pixels) + " and " + message_number(limits.max_expansion));
  }
  const ImageInfo& info = file.info;
  const std::string size = std::to_string(info.width) + "x" + std::to_string(info.height);
  if (info.width <= 0 || info.height <= 0) throw FormatError(what + " '" + path + "': the header says " + size + " pixels");
  const std::int64_t pixels = std::int64_t{info.width} * info.height;
  if (pixels > limits.max_pixels) {
    throw FormatError(what + " '" + path + "': the header says " + size + " = " + std::to_string(pixels) +
                      " pixels, more than ImageLimits::max_pixels = " + std::to_string(limits.max_pixels));
  }
  if (file.format == ImageFormat::pnm) return;  // parse_pnm_header found every raster byte in the file
  if (file.format == ImageFormat::png) check_png_chunks(file.bytes, path, what);
  const double decoded_bytes = static_cast<double>(pixels) * info.channels * (info.bits_per_channel / 8);
  if (decoded_bytes > limits.max_expansion * static_cast<double>(file.bytes.size())) {
    throw FormatError(what + " '" + path + "': the " + format_name(file.format) + " header says " + size + " x " +
                      std::to_string(info.channels) + " channels, " + std::to_string(static_cast<long long>(decoded_bytes)) +
                      " bytes from a file of " + std::to_string(file.bytes.size()) + ", more than ImageLimits::max_expansion = " +
                      message_number(limits.max_expansion) + " per byte: most of its pixels cannot be in the file");
  }
}

/// Throws FormatError unless the decoder gave what the header promised.
inline void check_decoded(const ImageFile& file, const void* pixels, int width, int height, int channels, const std::string& path,
                          const std::string& what) {
  if (pixels == nullptr) throw not_an_image(what, path);
  if (width != file.info.width || height != file.info.height || channels != file.info.channels) {
    throw FormatError(what + " '" + path + "': the decoder gave " + std::to_string(width) + "x" + std::to_string(height) + " x " +
                      std::to_string(channels) + ", the header says " + std::to_string(file.info.width) + "x" +
                      std::to_string(file.info.height) + " x " + std::to_string(file.info.channels));
  }
}

/// A decoded 8-bit image with the file's channels, top row first.
struct DecodedImage8 {
  std::unique_ptr<stbi_uc, StbiFree> stb_pixels;  ///< PNG, JPEG
  std::vector<std::uint8_t> own_pixels;           ///< PGM, PPM
  int channels = 0;
  const std::uint8_t* data() const { return stb_pixels ? stb_pixels.get() : own_pixels.data(); }
};

/// Decodes within `limits` to 8 bits per sample: 16-bit PNG samples keep their high byte
/// (stb's rule), PGM / PPM samples become round(255 s / maxval).
inline DecodedImage8 decode_8bit(const ImageFile& file, const ImageLimits& limits, const std::string& path, const std::string& what) {
  check_before_decoding(file, limits, path, what);
  DecodedImage8 out;
  out.channels = file.info.channels;
  if (file.format == ImageFormat::pnm) {
    const std::size_t samples = std::size_t(file.info.width) * std::size_t(file.info.height) * std::size_t(file.info.channels);
    const auto maxval = static_cast<std::uint32_t>(file.pnm.maxval);
    out.own_pixels.resize(samples);
    for (std::size_t i = 0; i < samples; ++i) {
      const std::uint32_t value = pnm_sample(file.bytes, file.pnm, i, path, what);
      out.own_pixels[i] = static_cast<std::uint8_t>((value * 255u + maxval / 2) / maxval);
    }
    return out;
  }
  int width = 0, height = 0, channels = 0;
  out.stb_pixels.reset(stbi_load_from_memory(file.bytes.data(), file.length(), &width, &height, &channels, 0));
  check_decoded(file, out.stb_pixels.get(), width, height, channels, path, what);
  return out;
}

/// Buffer that stbi_write_png_to_func appends to. The callback runs inside C code, so it
/// must not throw: an allocation failure is recorded and reported afterwards.
struct PngSink {
  std::vector<std::uint8_t> bytes;
  bool failed = false;

  static void append(void* context, void* data, int size) {
    auto* sink = static_cast<PngSink*>(context);
    if (sink->failed || size <= 0) return;
    try {
      const auto* begin = static_cast<const std::uint8_t*>(data);
      sink->bytes.insert(sink->bytes.end(), begin, begin + size);
    } catch (...) {
      sink->failed = true;
    }
  }
};

/// The folder part of a path ("" when it has none).
inline std::string parent_folder(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return {};
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

/// Writes `bytes` to `path`, replacing it. Throws IoError naming the path and the system's
/// reason; a partly written file is removed.
inline void write_encoded_file(const std::string& path, const std::vector<std::uint8_t>& bytes, const std::string& what) {
  struct FileCloser {
    void operator()(std::FILE* file) const noexcept { std::fclose(file); }
  };
  errno = 0;
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) {
    const int error = errno;
    std::string problem = "cannot open for writing";
    if (error != 0) problem += " (" + std::generic_category().message(error) + ")";
    const std::string folder = parent_folder(path);
    if (!folder.empty() && !is_directory(folder)) problem += ": the directory '" + folder + "' does not exist";
    throw IoError(what + " '" + path + "': " + problem);
  }
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), file.get()) == bytes.size();
  errno = 0;
  const bool closed = std::fclose(file.release()) == 0;
  if (!written || !closed) {
    const int error = errno;
    std::remove(path.c_str());
    throw IoError(what + " '" + path + "': writing failed" + (error != 0 ? " (" + std::generic_category().message(error) + ")" : std::string()));
  }
}

/// Encodes `width x height` pixels of `channels` interleaved bytes as PNG and writes them.
inline void write_png_bytes(const std::string& path, const std::uint8_t* pixels, int width, int height, int channels,
                            const std::string& what) {
  if (static_cast<long long>(width) * channels > INT_MAX) {
    throw InvalidArgument(what + " '" + path + "': image rows of " + std::to_string(width) + " pixels are too wide for PNG output");
  }
  PngSink sink;
  const int ok = stbi_write_png_to_func(&PngSink::append, &sink, width, height, channels, pixels, width * channels);
  if (ok == 0 || sink.failed) throw Error(what + " '" + path + "': PNG encoding failed (out of memory?)");
  write_encoded_file(path, sink.bytes, what);
}

inline void check_writable_image(bool empty, int width, int height, const std::string& path, const std::string& what) {
  if (empty || width <= 0 || height <= 0) {
    throw InvalidArgument(what + " '" + path + "': the image is empty (" + std::to_string(width) + "x" + std::to_string(height) +
                          "), nothing to write");
  }
}

}  // namespace detail

/// Width, height, channel count and bit depth of an image file, decoding the header only.
/// Throws IoError (missing or unreadable) or FormatError (not an image lcec reads, or a
/// corrupt header), naming `path`. No limits apply: nothing is allocated for pixels.
inline ImageInfo read_image_info(const std::string& path) { return detail::open_image_file(path, "read_image_info").info; }

/// An image file as 8-bit RGB, top row first: grey is replicated to r = g = b, alpha is
/// dropped (not blended), 16-bit PNG samples keep their high byte, PGM / PPM samples scale
/// by 255 / maxval. Throws IoError (missing or unreadable) or FormatError (not an image lcec
/// reads, truncated, corrupt, above `limits`), naming `path`.
inline Image<Rgb8> read_image_rgb(const std::string& path, const ImageLimits& limits = {}) {
  const std::string what = "read_image_rgb";
  const detail::ImageFile file = detail::open_image_file(path, what);
  const detail::DecodedImage8 decoded = detail::decode_8bit(file, limits, path, what);
  Image<Rgb8> image(file.info.width, file.info.height);
  const std::uint8_t* src = decoded.data();
  const auto step = static_cast<std::size_t>(decoded.channels);
  const bool colour = decoded.channels >= 3;
  Rgb8* dst = image.data();
  for (std::size_t i = 0, n = image.size(); i < n; ++i, src += step) {
    dst[i] = colour ? Rgb8{src[0], src[1], src[2]} : Rgb8{src[0], src[0], src[0]};
  }
  return image;
}

/// An image file as 8-bit grey (1 channel), top row first. Grey files are taken as they
/// are; colour files become the BT.601 luma `0.299 r + 0.587 g + 0.114 b`, rounded (the
/// same weights as lcec::luma); alpha is dropped. Errors as read_image_rgb.
inline Image<std::uint8_t> read_image_grey(const std::string& path, const ImageLimits& limits = {}) {
  const std::string what = "read_image_grey";
  const detail::ImageFile file = detail::open_image_file(path, what);
  const detail::DecodedImage8 decoded = detail::decode_8bit(file, limits, path, what);
  Image<std::uint8_t> image(file.info.width, file.info.height, 1);
  const std::uint8_t* src = decoded.data();
  const auto step = static_cast<std::size_t>(decoded.channels);
  const bool colour = decoded.channels >= 3;
  std::uint8_t* dst = image.data();
  for (std::size_t i = 0, n = image.size(); i < n; ++i, src += step) {
    dst[i] = colour ? static_cast<std::uint8_t>(std::lround(std::min(255.0f, luma(Rgb8{src[0], src[1], src[2]})))) : src[0];
  }
  return image;
}

/// A 16-bit image file (PNG, PGM or PPM; e.g. a KITTI depth map, depth = value / 256 m,
/// 0 = no measurement) with its samples and channels as stored (1 for depth maps), top row
/// first. An 8-bit file is a FormatError rather than being scaled up silently: use
/// read_image_grey or read_image_rgb for it. Other errors as read_image_rgb.
inline Image<std::uint16_t> read_image_u16(const std::string& path, const ImageLimits& limits = {}) {
  const std::string what = "read_image_u16";
  const detail::ImageFile file = detail::open_image_file(path, what);
  const ImageInfo& info = file.info;
  if (info.bits_per_channel != 16) {
    throw FormatError(what + " '" + path + "': expected a 16-bit image, the file has 8-bit samples (" + std::to_string(info.width) + "x" +
                      std::to_string(info.height) + ", " + std::to_string(info.channels) +
                      " channels); read it with read_image_grey or read_image_rgb");
  }
  detail::check_before_decoding(file, limits, path, what);
  Image<std::uint16_t> image(info.width, info.height, info.channels);
  std::uint16_t* dst = image.data();
  const std::size_t samples = image.size();
  if (file.format == detail::ImageFormat::pnm) {
    for (std::size_t i = 0; i < samples; ++i) dst[i] = detail::pnm_sample(file.bytes, file.pnm, i, path, what);
    return image;
  }
  int width = 0, height = 0, channels = 0;
  const std::unique_ptr<stbi_us, detail::StbiFree> pixels(
      stbi_load_16_from_memory(file.bytes.data(), file.length(), &width, &height, &channels, 0));
  detail::check_decoded(file, pixels.get(), width, height, channels, path, what);
  std::copy(pixels.get(), pixels.get() + samples, dst);
  return image;
}

/// Writes an RGB image (one Rgb8 per pixel, i.e. `channels() == 1`) as an 8-bit RGB PNG.
/// Throws InvalidArgument (empty image, more than one Rgb8 per pixel) or IoError (cannot
/// create or write the file, e.g. its directory is missing), naming `path`.
inline void write_png(const std::string& path, const Image<Rgb8>& image) {
  const std::string what = "write_png";
  detail::check_writable_image(image.empty(), image.width(), image.height(), path, what);
  if (image.channels() != 1) {
    throw InvalidArgument(what + " '" + path + "': an Image<Rgb8> must hold one Rgb8 per pixel (channels() == 1), got " +
                          std::to_string(image.channels()));
  }
  std::vector<std::uint8_t> bytes(image.size() * 3);
  const Rgb8* src = image.data();
  for (std::size_t i = 0, n = image.size(); i < n; ++i) {
    bytes[3 * i + 0] = src[i].r;
    bytes[3 * i + 1] = src[i].g;
    bytes[3 * i + 2] = src[i].b;
  }
  detail::write_png_bytes(path, bytes.data(), image.width(), image.height(), 3, what);
}

/// Writes an 8-bit image as PNG: 1 channel grey, 2 grey + alpha, 3 RGB, 4 RGBA. Errors as
/// the Rgb8 overload.
inline void write_png(const std::string& path, const Image<std::uint8_t>& image) {
  const std::string what = "write_png";
  detail::check_writable_image(image.empty(), image.width(), image.height(), path, what);
  detail::write_png_bytes(path, image.data(), image.width(), image.height(), image.channels(), what);
}

/// Writes a float image of 1 (grey) or 3 (RGB) channels as an 8-bit PNG: each value v
/// becomes round(255 (v - lo) / (hi - lo)) after clamping to [lo, hi]; NaN is written as 0
/// (so that holes of a depth or score map stay visible as black). Throws InvalidArgument for
/// an empty image, 2 or 4 channels, or lo, hi not finite with lo < hi; IoError as above.
inline void write_png(const std::string& path, const Image<float>& image, float lo = 0.f, float hi = 1.f) {
  const std::string what = "write_png";
  detail::check_writable_image(image.empty(), image.width(), image.height(), path, what);
  if (image.channels() != 1 && image.channels() != 3) {
    throw InvalidArgument(what + " '" + path + "': a float image must have 1 (grey) or 3 (RGB) channels, got " +
                          std::to_string(image.channels()));
  }
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    throw InvalidArgument(what + " '" + path + "': the value range must be finite with lo < hi, got lo = " + std::to_string(lo) +
                          ", hi = " + std::to_string(hi));
  }
  const double scale = 255.0 / (static_cast<double>(hi) - static_cast<double>(lo));
  std::vector<std::uint8_t> bytes(image.size());
  const float* src = image.data();
  for (std::size_t i = 0, n = image.size(); i < n; ++i) {
    const double level = (static_cast<double>(src[i]) - lo) * scale;
    // NaN fails both comparisons and lands on 0 with the negative values.
    bytes[i] = level > 0.0 ? static_cast<std::uint8_t>(std::lround(std::min(level, 255.0))) : std::uint8_t(0);
  }
  detail::write_png_bytes(path, bytes.data(), image.width(), image.height(), image.channels(), what);
}

}  // namespace lcec
