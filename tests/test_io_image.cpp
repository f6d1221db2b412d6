// Image files: PNG round trips, the float -> 8-bit mapping, 16-bit PNGs (built by hand
// below, since stb_image_write only writes 8-bit), PGM / PPM, JPEG, the limits, real camera
// frames, and bad input (including the hostile files of issue 16).

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "lcec/io/image_io.hpp"
#include "lcec/io/detail/image_formats.hpp"
#include "test_data.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

std::string tmp_path(const std::string& name) { return std::string(LCEC_TEST_TMP_DIR) + "/io_image_" + name; }

void write_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  REQUIRE_MESSAGE(out.good(), "cannot create " << path);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  REQUIRE(out.good());
}

std::vector<std::uint8_t> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE_MESSAGE(in.good(), "cannot open " << path);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A deterministic colourful test pattern that exercises every byte position.
lcec::Image<lcec::Rgb8> pattern_rgb(int width, int height) {
  lcec::Image<lcec::Rgb8> image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image(x, y) = lcec::Rgb8{static_cast<std::uint8_t>(x * 37 + y * 11), static_cast<std::uint8_t>(y * 53 + 7),
                               static_cast<std::uint8_t>((x * y * 29 + x) % 256)};
    }
  }
  return image;
}

// --- a minimal PNG encoder for 16-bit grey images (stored deflate blocks) ---------------

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc & 1u) != 0 ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
  }
  return ~crc;
}

void put_u32_be(std::vector<std::uint8_t>& out, std::uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(value >> shift));
}

void put_chunk(std::vector<std::uint8_t>& png, const char type[4], const std::vector<std::uint8_t>& data) {
  put_u32_be(png, static_cast<std::uint32_t>(data.size()));
  std::vector<std::uint8_t> body(type, type + 4);
  body.insert(body.end(), data.begin(), data.end());
  png.insert(png.end(), body.begin(), body.end());
  put_u32_be(png, crc32(body.data(), body.size()));
}

// 16-bit grey PNG of `values` (row-major, width x height), samples big-endian as PNG stores them.
std::vector<std::uint8_t> encode_png_grey16(int width, int height, const std::vector<std::uint16_t>& values) {
  std::vector<std::uint8_t> raw;  // filter byte 0 (none) + samples, per row
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    for (int x = 0; x < width; ++x) {
      const std::uint16_t v = values[static_cast<std::size_t>(y * width + x)];
      raw.push_back(static_cast<std::uint8_t>(v >> 8));
      raw.push_back(static_cast<std::uint8_t>(v & 0xFF));
    }
  }
  std::vector<std::uint8_t> zlib = {0x78, 0x01};
  for (std::size_t start = 0; start < raw.size() || start == 0; start += 65535) {
    const std::size_t length = std::min<std::size_t>(65535, raw.size() - start);
    const bool last = start + length >= raw.size();
    zlib.push_back(last ? 1 : 0);  // BFINAL, BTYPE = 00 (stored)
    zlib.push_back(static_cast<std::uint8_t>(length & 0xFF));
    zlib.push_back(static_cast<std::uint8_t>(length >> 8));
    zlib.push_back(static_cast<std::uint8_t>(~length & 0xFF));
    zlib.push_back(static_cast<std::uint8_t>((~length >> 8) & 0xFF));
    zlib.insert(zlib.end(), raw.begin() + static_cast<std::ptrdiff_t>(start), raw.begin() + static_cast<std::ptrdiff_t>(start + length));
    if (last) break;
  }
  std::uint32_t a = 1, b = 0;  // Adler-32 of the uncompressed stream
  for (std::uint8_t byte : raw) {
    a = (a + byte) % 65521u;
    b = (b + a) % 65521u;
  }
  put_u32_be(zlib, (b << 16) | a);

  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> header;
  put_u32_be(header, static_cast<std::uint32_t>(width));
  put_u32_be(header, static_cast<std::uint32_t>(height));
  header.insert(header.end(), {16, 0, 0, 0, 0});  // bit depth 16, grey, deflate, no filter set, no interlace
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", zlib);
  put_chunk(png, "IEND", {});
  return png;
}

}  // namespace

TEST_CASE("write_png then read_image_rgb gives the RGB image back exactly") {
  const lcec::Image<lcec::Rgb8> image = pattern_rgb(13, 7);
  const std::string path = tmp_path("rgb.png");
  lcec::write_png(path, image);

  const lcec::Image<lcec::Rgb8> back = lcec::read_image_rgb(path);
  REQUIRE(back.width() == 13);
  REQUIRE(back.height() == 7);
  REQUIRE(back.channels() == 1);
  for (int y = 0; y < 7; ++y) {
    for (int x = 0; x < 13; ++x) {
      INFO("pixel (" << x << ", " << y << ")");
      CHECK(back(x, y) == image(x, y));
    }
  }

  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 13);
  CHECK(info.height == 7);
  CHECK(info.channels == 3);
  CHECK(info.bits_per_channel == 8);
}

TEST_CASE("write_png then read_image_grey gives the grey image back exactly; as RGB it is r = g = b") {
  lcec::Image<std::uint8_t> grey(6, 9, 1);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 6; ++x) grey(x, y) = static_cast<std::uint8_t>((x * 43 + y * 29) % 256);
  }
  grey(0, 0) = 0;
  grey(5, 8) = 255;
  const std::string path = tmp_path("grey.png");
  lcec::write_png(path, grey);

  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 6);
  CHECK(info.height == 9);
  CHECK(info.channels == 1);

  const lcec::Image<std::uint8_t> back = lcec::read_image_grey(path);
  REQUIRE(back.width() == 6);
  REQUIRE(back.height() == 9);
  REQUIRE(back.channels() == 1);
  const lcec::Image<lcec::Rgb8> rgb = lcec::read_image_rgb(path);
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 6; ++x) {
      INFO("pixel (" << x << ", " << y << ")");
      CHECK(back(x, y) == grey(x, y));
      CHECK(rgb(x, y) == lcec::Rgb8{grey(x, y), grey(x, y), grey(x, y)});
    }
  }
}

TEST_CASE("read_image_grey of an RGB PNG is the BT.601 luma within 1") {
  lcec::Image<lcec::Rgb8> image = pattern_rgb(16, 16);
  // The primaries and extremes, where an 8-bit integer approximation of the weights errs most.
  const lcec::Rgb8 corners[] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}, {0, 0, 0}, {255, 0, 255}, {1, 254, 3}};
  for (int i = 0; i < 7; ++i) image(i, 0) = corners[i];
  const std::string path = tmp_path("luma.png");
  lcec::write_png(path, image);

  const lcec::Image<std::uint8_t> grey = lcec::read_image_grey(path);
  REQUIRE(grey.width() == 16);
  REQUIRE(grey.height() == 16);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 16; ++x) {
      const lcec::Rgb8 p = image(x, y);
      const double expected = 0.299 * p.r + 0.587 * p.g + 0.114 * p.b;
      INFO("pixel (" << x << ", " << y << ") rgb " << int(p.r) << " " << int(p.g) << " " << int(p.b) << ": grey " << int(grey(x, y))
                     << ", luma " << expected);
      CHECK(std::abs(grey(x, y) - expected) <= 1.0);
    }
  }
}

TEST_CASE("alpha is dropped: RGBA and grey + alpha PNGs") {
  lcec::Image<std::uint8_t> rgba(3, 2, 4);
  lcec::Image<std::uint8_t> grey_alpha(3, 2, 2);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      for (int c = 0; c < 4; ++c) rgba(x, y, c) = static_cast<std::uint8_t>(40 * x + 100 * y + 10 * c + 3);
      grey_alpha(x, y, 0) = static_cast<std::uint8_t>(70 * x + 20 * y);
      grey_alpha(x, y, 1) = static_cast<std::uint8_t>(x == 0 ? 0 : 128);  // transparent / half
    }
  }
  const std::string rgba_path = tmp_path("rgba.png");
  const std::string ga_path = tmp_path("grey_alpha.png");
  lcec::write_png(rgba_path, rgba);
  lcec::write_png(ga_path, grey_alpha);

  CHECK(lcec::read_image_info(rgba_path).channels == 4);
  CHECK(lcec::read_image_info(ga_path).channels == 2);

  const lcec::Image<lcec::Rgb8> rgb = lcec::read_image_rgb(rgba_path);
  const lcec::Image<std::uint8_t> grey = lcec::read_image_grey(ga_path);
  const lcec::Image<lcec::Rgb8> grey_as_rgb = lcec::read_image_rgb(ga_path);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      INFO("pixel (" << x << ", " << y << ")");
      CHECK(rgb(x, y) == lcec::Rgb8{rgba(x, y, 0), rgba(x, y, 1), rgba(x, y, 2)});
      CHECK(grey(x, y) == grey_alpha(x, y, 0));
      const std::uint8_t g = grey_alpha(x, y, 0);
      CHECK(grey_as_rgb(x, y) == lcec::Rgb8{g, g, g});
    }
  }
}

TEST_CASE("write_png of a float image maps [lo, hi] to 0..255, clamps, writes NaN as 0") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> values = {0.f, 1.f, 0.5f, -0.3f, 1.7f, nan, inf, -inf, 0.25f, 0.01f, 0.999f};
  lcec::Image<float> image(static_cast<int>(values.size()), 1, 1);
  for (std::size_t i = 0; i < values.size(); ++i) image(static_cast<int>(i), 0) = values[i];

  SUBCASE("default range [0, 1]") {
    const std::string path = tmp_path("float01.png");
    lcec::write_png(path, image);
    const lcec::Image<std::uint8_t> back = lcec::read_image_grey(path);
    REQUIRE(back.width() == static_cast<int>(values.size()));
    CHECK(back(0, 0) == 0);
    CHECK(back(1, 0) == 255);
    CHECK((back(2, 0) == 127 || back(2, 0) == 128));
    CHECK(back(3, 0) == 0);    // below lo
    CHECK(back(4, 0) == 255);  // above hi
    CHECK(back(5, 0) == 0);    // NaN
    CHECK(back(6, 0) == 255);  // +inf
    CHECK(back(7, 0) == 0);    // -inf
    CHECK((back(8, 0) == 63 || back(8, 0) == 64));
    CHECK(back(9, 0) == 3);     // 2.55 rounds up, not down
    CHECK(back(10, 0) == 255);  // 254.7
  }
  SUBCASE("a given range [-1, 3]") {
    const std::string path = tmp_path("float_range.png");
    lcec::write_png(path, image, -1.f, 3.f);
    const lcec::Image<std::uint8_t> back = lcec::read_image_grey(path);
    CHECK((back(0, 0) == 63 || back(0, 0) == 64));    // 0 is a quarter of the way
    CHECK((back(1, 0) == 127 || back(1, 0) == 128));  // 1 is half way
    CHECK(back(4, 0) == 172);                         // (1.7 + 1) / 4 * 255 = 172.1
  }
  SUBCASE("three channels become an RGB PNG") {
    lcec::Image<float> rgb(2, 1, 3);
    const float channels[6] = {0.f, 0.5f, 1.f, 1.f, 0.f, 2.f};
    for (int i = 0; i < 6; ++i) rgb.data()[i] = channels[i];
    const std::string path = tmp_path("float_rgb.png");
    lcec::write_png(path, rgb);
    CHECK(lcec::read_image_info(path).channels == 3);
    const lcec::Image<lcec::Rgb8> back = lcec::read_image_rgb(path);
    CHECK(back(0, 0).r == 0);
    CHECK((back(0, 0).g == 127 || back(0, 0).g == 128));
    CHECK(back(0, 0).b == 255);
    CHECK(back(1, 0) == lcec::Rgb8{255, 0, 255});
  }
}

TEST_CASE("write_png rejects empty images, bad channel counts and bad float ranges") {
  const std::string path = tmp_path("never_written.png");
  std::string message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<lcec::Rgb8>()); });
  CHECK(contains(message, path));
  CHECK(contains(message, "empty"));
  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<std::uint8_t>(0, 5, 1)); });
  CHECK(contains(message, "empty"));
  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<float>(4, 0, 1)); });
  CHECK(contains(message, "empty"));

  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<float>(4, 4, 2)); });
  CHECK(contains(message, path));
  CHECK(contains(message, "got 2"));
  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<float>(4, 4, 4)); });
  CHECK(contains(message, "got 4"));
  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<lcec::Rgb8>(4, 4, 3)); });
  CHECK(contains(message, "one Rgb8 per pixel"));

  message = message_of<lcec::InvalidArgument>([&] { lcec::write_png(path, lcec::Image<float>(4, 4, 1), 1.f, 1.f); });
  CHECK(contains(message, "lo < hi"));
  message = message_of<lcec::InvalidArgument>(
      [&] { lcec::write_png(path, lcec::Image<float>(4, 4, 1), 0.f, std::numeric_limits<float>::infinity()); });
  CHECK(contains(message, "finite"));
  CHECK_FALSE(lcec::detail::is_regular_file(path));
}

TEST_CASE("read_image_u16 gives 16-bit samples as stored; 8-bit readers take their high byte") {
  const int width = 5, height = 3;
  std::vector<std::uint16_t> values;
  for (int i = 0; i < width * height; ++i) values.push_back(static_cast<std::uint16_t>(i * 4099 + 1));
  values[0] = 0;
  values[1] = 1;
  values[2] = 256;  // high byte only: a swapped byte order would read 1
  values[3] = 65535;
  values[4] = 12345;
  const std::string path = tmp_path("depth16.png");
  write_bytes(path, encode_png_grey16(width, height, values));

  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == width);
  CHECK(info.height == height);
  CHECK(info.channels == 1);
  CHECK(info.bits_per_channel == 16);

  const lcec::Image<std::uint16_t> depth = lcec::read_image_u16(path);
  REQUIRE(depth.width() == width);
  REQUIRE(depth.height() == height);
  REQUIRE(depth.channels() == 1);
  const lcec::Image<std::uint8_t> grey = lcec::read_image_grey(path);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const std::uint16_t expected = values[static_cast<std::size_t>(y * width + x)];
      INFO("pixel (" << x << ", " << y << ")");
      CHECK(depth(x, y) == expected);
      CHECK(std::abs(grey(x, y) - expected / 257.0) <= 1.0);
    }
  }

  // An 8-bit PNG is refused rather than silently scaled by 257.
  const std::string path8 = tmp_path("not16.png");
  lcec::write_png(path8, lcec::Image<std::uint8_t>(4, 4, 1, 200));
  const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_u16(path8); });
  CHECK(contains(message, path8));
  CHECK(contains(message, "16-bit"));
  CHECK(contains(message, "8-bit"));
}

// One test case per data set (not subcases): LCEC_REQUIRE_DATA returns from the test case,
// which would hide the subcases after a skipped one.
TEST_CASE("real data: a KITTI raw PNG decodes at 1242x375" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const std::string path = data_path + "/image_02/data/0000000000.png";
  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 1242);
  CHECK(info.height == 375);
  CHECK(info.channels == 3);
  const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(path);
  CHECK(image.width() == 1242);
  CHECK(image.height() == 375);
  const lcec::Image<std::uint8_t> grey = lcec::read_image_grey(path);
  CHECK(grey.width() == 1242);
  CHECK(grey.height() == 375);
  // A real photo, not a constant fill: grey levels spread over most of the range.
  int lowest = 255, highest = 0;
  for (std::size_t i = 0; i < grey.size(); ++i) {
    lowest = std::min<int>(lowest, grey.data()[i]);
    highest = std::max<int>(highest, grey.data()[i]);
  }
  CHECK(highest - lowest > 150);
  CHECK(std::abs(grey(600, 200) - lcec::luma(image(600, 200))) <= 1.0f);
}

TEST_CASE("real data: a nuScenes JPEG decodes at 1600x900" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("nuscenes_mini_sample");
  std::string path;
  for (const auto& entry : std::filesystem::directory_iterator(data_path + "/CAM_FRONT")) {
    if (entry.path().extension() == ".jpg") path = entry.path().string();
  }
  REQUIRE_MESSAGE(!path.empty(), "no .jpg in " << data_path << "/CAM_FRONT");
  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 1600);
  CHECK(info.height == 900);
  const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(path);
  CHECK(image.width() == 1600);
  CHECK(image.height() == 900);
  CHECK(image(0, 0) != image(800, 450));
}

TEST_CASE("real data: the pjlab OpenCalib PNG decodes at 1920x1200" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("pjlab_opencalib");
  const std::string path = data_path + "/scene_auto/calib.png";
  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 1920);
  CHECK(info.height == 1200);
  const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(path);
  CHECK(image.width() == 1920);
  CHECK(image.height() == 1200);
}

TEST_CASE("a missing file is an IoError naming the path") {
  const std::string path = tmp_path("does_not_exist.png");
  std::remove(path.c_str());
  for (int reader = 0; reader < 4; ++reader) {
    CAPTURE(reader);
    const std::string message = message_of<lcec::IoError>([&] {
      if (reader == 0) (void)lcec::read_image_rgb(path);
      if (reader == 1) (void)lcec::read_image_grey(path);
      if (reader == 2) (void)lcec::read_image_u16(path);
      if (reader == 3) (void)lcec::read_image_info(path);
    });
    CHECK(contains(message, path));
    CHECK(contains(message, "cannot open"));
  }
  const std::string message = message_of<lcec::IoError>([&] { (void)lcec::read_image_rgb(LCEC_TEST_TMP_DIR); });
  CHECK(contains(message, "directory"));
}

TEST_CASE("bytes that are not an image are a FormatError naming the path and the reason") {
  SUBCASE("a text file renamed .png") {
    const std::string path = tmp_path("text.png");
    const std::string text = "this is a text file, not a picture\n";
    write_bytes(path, std::vector<std::uint8_t>(text.begin(), text.end()));
    for (int reader = 0; reader < 4; ++reader) {
      CAPTURE(reader);
      const std::string message = message_of<lcec::FormatError>([&] {
        if (reader == 0) (void)lcec::read_image_rgb(path);
        if (reader == 1) (void)lcec::read_image_grey(path);
        if (reader == 2) (void)lcec::read_image_u16(path);
        if (reader == 3) (void)lcec::read_image_info(path);
      });
      CHECK(contains(message, path));
      CHECK(contains(message, "not a PNG, JPEG or binary PGM/PPM file"));
    }
  }
  SUBCASE("an empty file") {
    const std::string path = tmp_path("empty.png");
    write_bytes(path, {});
    const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path); });
    CHECK(contains(message, path));
    CHECK(contains(message, "empty"));
  }
  SUBCASE("the first 100 bytes of a PNG") {
    // A noisy image so that the PNG is far longer than 100 bytes.
    lcec::Image<lcec::Rgb8> noisy(64, 64);
    std::uint32_t state = 12345;
    for (std::size_t i = 0; i < noisy.size(); ++i) {
      state = state * 1664525u + 1013904223u;
      noisy.data()[i] = lcec::Rgb8{static_cast<std::uint8_t>(state >> 24), static_cast<std::uint8_t>(state >> 16),
                                   static_cast<std::uint8_t>(state >> 8)};
    }
    const std::string full = tmp_path("full.png");
    lcec::write_png(full, noisy);
    std::vector<std::uint8_t> bytes = read_bytes(full);
    REQUIRE(bytes.size() > 1000);
    bytes.resize(100);
    const std::string path = tmp_path("truncated.png");
    write_bytes(path, bytes);

    // The header is intact, so the header-only query still answers ...
    const lcec::ImageInfo info = lcec::read_image_info(path);
    CHECK(info.width == 64);
    CHECK(info.height == 64);
    // ... but decoding is refused: the IDAT chunk runs past the end of the file.
    std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path); });
    CHECK(contains(message, path));
    CHECK(contains(message, "truncated or corrupt PNG: the chunk at byte 33 claims"));
    message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_grey(path); });
    CHECK(contains(message, path));
  }
}

TEST_CASE("real data: the first 100 bytes of a KITTI PNG are a FormatError" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  std::vector<std::uint8_t> bytes = read_bytes(data_path + "/image_02/data/0000000000.png");
  REQUIRE(bytes.size() > 100);
  bytes.resize(100);
  const std::string path = tmp_path("kitti_truncated.png");
  write_bytes(path, bytes);
  const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path); });
  CHECK(contains(message, path));
  // Refused before stb decodes: its first IDAT chunk runs past the end of the file.
  CHECK(contains(message, "truncated or corrupt PNG"));
  MESSAGE("truncated KITTI PNG: " << message);
}

TEST_CASE("write_png into a missing directory is an IoError naming the path") {
  const std::string folder = std::string(LCEC_TEST_TMP_DIR) + "/io_image_no_such_folder";
  std::filesystem::remove_all(folder);
  const std::string path = folder + "/out.png";
  std::string message = message_of<lcec::IoError>([&] { lcec::write_png(path, pattern_rgb(4, 4)); });
  CHECK(contains(message, path));
  CHECK(contains(message, "cannot open for writing"));
  CHECK(contains(message, "does not exist"));
  message = message_of<lcec::IoError>([&] { lcec::write_png(path, lcec::Image<float>(2, 2, 1, 0.5f)); });
  CHECK(contains(message, path));
  // A directory in place of the file.
  message = message_of<lcec::IoError>([&] { lcec::write_png(LCEC_TEST_TMP_DIR, pattern_rgb(4, 4)); });
  CHECK(contains(message, LCEC_TEST_TMP_DIR));
}

namespace {

// A binary PGM (1 channel) or PPM (3 channels) of `samples`, 2 bytes big-endian when
// maxval > 255; `header_extra` goes between the magic number and the width (comments).
std::vector<std::uint8_t> encode_pnm(int width, int height, int channels, int maxval, const std::vector<std::uint16_t>& samples,
                                     const std::string& header_extra = " ") {
  const std::string header = std::string(channels == 1 ? "P5" : "P6") + header_extra + std::to_string(width) + " " + std::to_string(height) +
                             "\n" + std::to_string(maxval) + "\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  for (std::uint16_t v : samples) {
    if (maxval > 255) bytes.push_back(static_cast<std::uint8_t>(v >> 8));
    bytes.push_back(static_cast<std::uint8_t>(v & 0xFF));
  }
  return bytes;
}

// Every reader's FormatError message for `path` (read_image_u16 is left out for 8-bit files).
std::vector<std::string> format_errors_of_all_readers(const std::string& path) {
  std::vector<std::string> messages;
  messages.push_back(message_of<lcec::FormatError>([&] { (void)lcec::read_image_info(path); }));
  messages.push_back(message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path); }));
  messages.push_back(message_of<lcec::FormatError>([&] { (void)lcec::read_image_grey(path); }));
  messages.push_back(message_of<lcec::FormatError>([&] { (void)lcec::read_image_u16(path); }));
  return messages;
}

void append_to_vector(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* begin = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), begin, begin + size);
}

}  // namespace

TEST_CASE("PGM and PPM, 8 and 16 bit, decode exactly; 16-bit samples come as stored or scaled by 255 / maxval") {
  const int width = 7, height = 5;
  for (int channels : {1, 3}) {
    for (int maxval : {255, 1023, 65535}) {
      CAPTURE(channels);
      CAPTURE(maxval);
      std::vector<std::uint16_t> samples;
      for (int i = 0; i < width * height * channels; ++i) samples.push_back(static_cast<std::uint16_t>((i * 7919 + 3) % (maxval + 1)));
      samples[0] = 0;
      samples[1] = static_cast<std::uint16_t>(maxval);
      const std::string path = tmp_path("pnm_" + std::to_string(channels) + "_" + std::to_string(maxval) + ".pnm");
      write_bytes(path, encode_pnm(width, height, channels, maxval, samples, " # a comment\n "));

      const lcec::ImageInfo info = lcec::read_image_info(path);
      CHECK(info.width == width);
      CHECK(info.height == height);
      CHECK(info.channels == channels);
      CHECK(info.bits_per_channel == (maxval > 255 ? 16 : 8));

      const auto level = [&](std::size_t i) { return static_cast<int>(std::lround(255.0 * samples[i] / maxval)); };
      const lcec::Image<lcec::Rgb8> rgb = lcec::read_image_rgb(path);
      const lcec::Image<std::uint8_t> grey = lcec::read_image_grey(path);
      REQUIRE(rgb.width() == width);
      REQUIRE(grey.height() == height);
      for (int p = 0; p < width * height; ++p) {
        const auto i = static_cast<std::size_t>(p * channels);
        const lcec::Rgb8 got = rgb.data()[p];
        const lcec::Rgb8 expected = channels == 1 ? lcec::Rgb8{static_cast<std::uint8_t>(level(i)), static_cast<std::uint8_t>(level(i)),
                                                                static_cast<std::uint8_t>(level(i))}
                                                  : lcec::Rgb8{static_cast<std::uint8_t>(level(i)), static_cast<std::uint8_t>(level(i + 1)),
                                                                static_cast<std::uint8_t>(level(i + 2))};
        INFO("pixel " << p);
        CHECK(got == expected);
        CHECK(std::abs(grey.data()[p] - lcec::luma(expected)) <= 0.5f + 1e-3f);
      }
      if (maxval > 255) {
        const lcec::Image<std::uint16_t> raw = lcec::read_image_u16(path);
        REQUIRE(raw.channels() == channels);
        for (std::size_t i = 0; i < samples.size(); ++i) CHECK(raw.data()[i] == samples[i]);
      } else {
        CHECK(contains(message_of<lcec::FormatError>([&] { (void)lcec::read_image_u16(path); }), "8-bit"));
      }
    }
  }
}

TEST_CASE("issue 16 item 1: a large 16-bit PGM decodes through every reader (stb's PNM path read past its buffer)") {
  const int width = 640, height = 480;
  std::vector<std::uint16_t> samples(static_cast<std::size_t>(width * height));
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = static_cast<std::uint16_t>(i * 37);
  const std::string path = tmp_path("grey16_large.pgm");
  write_bytes(path, encode_pnm(width, height, 1, 65535, samples));
  const lcec::Image<lcec::Rgb8> rgb = lcec::read_image_rgb(path);
  REQUIRE(rgb.width() == width);
  CHECK(rgb(639, 479).r == static_cast<std::uint8_t>(std::lround(samples.back() / 257.0)));
  CHECK(lcec::read_image_u16(path)(639, 479) == samples.back());
}

TEST_CASE("bad PGM / PPM files are FormatErrors naming the file and the problem") {
  const std::vector<std::uint16_t> four = {1, 2, 3, 4};
  struct Case {
    const char* name;
    std::vector<std::uint8_t> bytes;
    const char* expected;
  };
  const auto text = [](const std::string& value) { return std::vector<std::uint8_t>(value.begin(), value.end()); };
  std::vector<std::uint8_t> truncated = encode_pnm(2, 2, 1, 255, four);
  truncated.pop_back();
  std::vector<std::uint8_t> truncated16 = encode_pnm(2, 2, 1, 65535, four);
  truncated16.pop_back();
  const std::vector<Case> cases = {
      {"truncated raster", truncated, "truncated PGM/PPM"},
      {"truncated 16-bit raster", truncated16, "needs 8 bytes of pixels, the file has 7"},
      {"sample above maxval", encode_pnm(2, 2, 1, 3, four), "above the maxval 3"},
      {"zero width", text("P5 0 2 255\n1234"), "width is 0"},
      {"huge width", text("P5 99999999999999999999 2 255\n"), "width above"},
      {"maxval above 65535", text("P5 1 1 65536\n12"), "maxval above 65535"},
      {"missing height", text("P6 4\n"), "expected the height"},
      {"no whitespace after maxval", text("P5 1 1 255"), "one whitespace byte after the maxval"},
      {"ascii PGM", text("P2 1 1 255\n7\n"), "only binary P5 / P6"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string path = tmp_path("bad.pnm");
    write_bytes(path, c.bytes);
    std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path); });
    CHECK(contains(message, path));
    CHECK_MESSAGE(contains(message, c.expected), message);
  }
}

TEST_CASE("a JPEG written by stb decodes; one whose Huffman table has more than 256 codes is refused before stb sees it") {
  const lcec::Image<lcec::Rgb8> pattern = pattern_rgb(48, 32);
  std::vector<std::uint8_t> jpeg;
  REQUIRE(stbi_write_jpg_to_func(&append_to_vector, &jpeg, 48, 32, 3, pattern.data(), 95) != 0);
  const std::string path = tmp_path("pattern.jpg");
  write_bytes(path, jpeg);
  const lcec::ImageInfo info = lcec::read_image_info(path);
  CHECK(info.width == 48);
  CHECK(info.height == 32);
  const lcec::Image<lcec::Rgb8> decoded = lcec::read_image_rgb(path);
  REQUIRE(decoded.width() == 48);
  double sum_abs = 0.0;
  for (std::size_t i = 0; i < decoded.size(); ++i) sum_abs += std::abs(decoded.data()[i].g - pattern.data()[i].g);
  CHECK(sum_abs / static_cast<double>(decoded.size()) < 12.0);  // lossy at quality 95, but the same picture

  // Issue 16 item 2: SOI, a DHT of 300 codes, EOI (stb_image 2.27 writes past its tables).
  std::vector<std::uint8_t> hostile = {0xFF, 0xD8, 0xFF, 0xC4};
  const std::size_t length = 2 + 17 + 300;
  hostile.push_back(static_cast<std::uint8_t>(length >> 8));
  hostile.push_back(static_cast<std::uint8_t>(length & 0xFF));
  hostile.push_back(0x00);  // DC table 0
  for (int i = 0; i < 16; ++i) hostile.push_back(i < 15 ? 20 : 0);
  hostile.insert(hostile.end(), 300, 0x01);
  hostile.insert(hostile.end(), {0xFF, 0xD9});
  const std::string bad_path = tmp_path("dht300.jpg");
  write_bytes(bad_path, hostile);
  for (const std::string& message : format_errors_of_all_readers(bad_path)) {
    CHECK(contains(message, bad_path));
    CHECK(contains(message, "Huffman table of 300 codes"));
  }
  // Cut inside the segment: stb would read zeros for the rest of the table (found by
  // fuzz_image: counts summing to over 256 in a segment longer than the file).
  std::vector<std::uint8_t> cut(hostile.begin(), hostile.begin() + 40);
  write_bytes(bad_path, cut);
  for (const std::string& message : format_errors_of_all_readers(bad_path)) CHECK(contains(message, "runs past the end of the file"));
  // A segment with a table class of 2 is refused as well.
  hostile[6] = 0x20;
  write_bytes(bad_path, hostile);
  CHECK(contains(message_of<lcec::FormatError>([&] { (void)lcec::read_image_info(bad_path); }), "Huffman table class 2"));
}

TEST_CASE("formats lcec does not read (TGA, BMP, GIF) are refused before decoding") {
  // Issue 16 item 3: a 46-byte TGA whose header says 17994x17993 (stb decoded 5.7 GB of zeros).
  std::vector<std::uint8_t> tga(46, 0);
  tga[2] = 2;  // uncompressed true colour
  tga[12] = 0x4A, tga[13] = 0x46;  // width 17994
  tga[14] = 0x49, tga[15] = 0x46;  // height 17993
  tga[16] = 24;
  const std::string text_bmp = "BM this is a bitmap header";
  const std::string text_gif = "GIF89a....";
  for (const auto& bytes : {tga, std::vector<std::uint8_t>(text_bmp.begin(), text_bmp.end()), std::vector<std::uint8_t>(text_gif.begin(), text_gif.end())}) {
    const std::string path = tmp_path("other_format.img");
    write_bytes(path, bytes);
    for (const std::string& message : format_errors_of_all_readers(path)) {
      CHECK(contains(message, path));
      CHECK(contains(message, "not a PNG, JPEG or binary PGM/PPM file"));
    }
  }
}

TEST_CASE("ImageLimits: more pixels than max_pixels, or a header claiming far more pixels than the file holds, is refused") {
  const std::string path = tmp_path("limits.png");
  lcec::write_png(path, pattern_rgb(64, 64));
  lcec::ImageLimits small;
  small.max_pixels = 4095;
  std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(path, small); });
  CHECK(contains(message, path));
  CHECK(contains(message, "64x64 = 4096 pixels, more than ImageLimits::max_pixels = 4095"));
  small.max_pixels = 4096;
  CHECK(lcec::read_image_grey(path, small).width() == 64);

  // A PNG header saying 10000 x 10000 grey over an empty stored deflate block: 100 MB from
  // a file of 68 bytes.
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::vector<std::uint8_t> header;
  put_u32_be(header, 10000);
  put_u32_be(header, 10000);
  header.insert(header.end(), {8, 0, 0, 0, 0});
  put_chunk(png, "IHDR", header);
  put_chunk(png, "IDAT", {0x78, 0x01, 0x01, 0x00, 0x00, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x01});
  put_chunk(png, "IEND", {});
  const std::string huge = tmp_path("claims_10000.png");
  write_bytes(huge, png);
  CHECK(lcec::read_image_info(huge).width == 10000);  // the header alone allocates nothing
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_image_rgb(huge); });
  CHECK(contains(message, huge));
  CHECK(contains(message, "max_expansion"));
  CHECK(contains(message, "most of its pixels cannot be in the file"));

  // A chunk claiming more bytes than the file holds (stb reserved the claimed 1.5 GB for it).
  std::vector<std::uint8_t> liar = read_bytes(path);
  liar.resize(60);
  liar[33] = 0x5D, liar[34] = 0x00, liar[35] = 0x00, liar[36] = 0xA1;  // IDAT length 0x5D0000A1
  const std::string liar_path = tmp_path("chunk_past_end.png");
  write_bytes(liar_path, liar);
  CHECK(lcec::read_image_info(liar_path).width == 64);
  CHECK(contains(message_of<lcec::FormatError>([&] { (void)lcec::read_image_grey(liar_path); }), "claims 1560281249 bytes"));

  lcec::ImageLimits broken;
  broken.max_expansion = std::numeric_limits<double>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)lcec::read_image_rgb(path, broken); }), "ImageLimits"));
}
