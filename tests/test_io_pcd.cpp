// PCD reading and writing (ascii, binary, binary_compressed), the LZF codec, and the
// PJLab OpenCalib sample (PCD + OpenCalib json) projected with its reference calibration.

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/io/detail/lzf.hpp"
#include "lcec/io/opencalib.hpp"
#include "lcec/io/pcd.hpp"
#include "test_data.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

using lcec::PcdEncoding;
using lcec::PointXYZI;

std::string tmp_path(const std::string& name) { return std::string(LCEC_TEST_TMP_DIR) + "/io_pcd_" + name; }

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  REQUIRE(out.good());
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  REQUIRE(out.good());
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in.good());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Appends v's bytes in host order (the tests check the host is little-endian, as PCD is).
template <class T>
void put(std::string& out, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  out.append(bytes, sizeof(T));
}

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

/// An LZF stream of literal runs only: decodable by any LZF decoder, independent of
/// lcec's compressor.
std::string lzf_literals(const std::string& data) {
  std::string out;
  for (std::size_t i = 0; i < data.size(); i += 32) {
    const std::size_t n = std::min<std::size_t>(32, data.size() - i);
    out += static_cast<char>(n - 1);
    out += data.substr(i, n);
  }
  return out;
}

std::vector<std::uint8_t> to_vector(const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); }

std::vector<PointXYZI> random_cloud(std::size_t n, unsigned seed) {
  lcec::Random rng(seed);
  const auto coordinate = [&rng] { return static_cast<float>(rng.uniform(-80.0, 80.0)); };
  std::vector<PointXYZI> cloud(n);
  for (PointXYZI& p : cloud) {
    p.x = coordinate();
    p.y = coordinate();
    p.z = coordinate() / 20.f;
    p.intensity = static_cast<float>(rng.below(256));
  }
  // Hard values: extremes, denormals, signed zero, a NaN (organised clouds use it).
  if (n >= 6) {
    cloud[0] = {std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(), std::numeric_limits<float>::min(), 0.f};
    cloud[1] = {std::numeric_limits<float>::denorm_min(), -0.f, 1e-30f, 1e30f};
    cloud[2] = {1.f / 3.f, 2.f / 3.f, 123456.789f, 0.1f};
    cloud[3] = {std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f, 7.f};
  }
  return cloud;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Points with z > 0 in the camera that project inside the image.
int count_in_image(const std::vector<PointXYZI>& cloud, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T_camera_lidar) {
  int count = 0;
  for (const PointXYZI& p : cloud) {
    const Eigen::Vector3d p_camera = T_camera_lidar * Eigen::Vector3d(p.x, p.y, p.z);
    if (!(p_camera.z() > 0)) continue;
    Eigen::Vector2d uv;
    if (camera.project(p_camera, uv) && camera.in_image(uv)) ++count;
  }
  return count;
}

const char* encoding_name(PcdEncoding encoding) {
  switch (encoding) {
    case PcdEncoding::ascii:
      return "ascii";
    case PcdEncoding::binary:
      return "binary";
    case PcdEncoding::binary_compressed:
      return "binary_compressed";
  }
  return "?";
}

}  // namespace

// ---------------------------------------------------------------------------------------
// LZF

TEST_CASE("lzf: hand-made streams decode as the format says (literals, overlapping and long back-references)") {
  // "abc", then a back-reference of length 4 + 2 = 6 at distance 3: overlapping repeat.
  const std::vector<std::uint8_t> repeat = {0x02, 'a', 'b', 'c', (4 << 5) | 0, 0x02};
  const std::vector<std::uint8_t> decoded = lcec::detail::lzf_decompress(repeat.data(), repeat.size(), 9, "test");
  CHECK(std::string(decoded.begin(), decoded.end()) == "abcabcabc");

  // "a", then the longest back-reference: 7 + 255 + 2 = 264 bytes at distance 1.
  const std::vector<std::uint8_t> run = {0x00, 'x', 0xE0, 0xFF, 0x00};
  const std::vector<std::uint8_t> long_run = lcec::detail::lzf_decompress(run.data(), run.size(), 265, "test");
  CHECK(long_run == std::vector<std::uint8_t>(265, 'x'));

  // The largest distance, 8192: 13 bits of (distance - 1) spread over control and next byte.
  std::string data;
  lcec::Random rng(7);
  for (int i = 0; i < 8192; ++i) data += static_cast<char>('a' + rng.below(26));
  std::string stream = lzf_literals(data);
  stream += static_cast<char>((1 << 5) | 0x1F);  // length 1 + 2 = 3, high bits of 8191
  stream += static_cast<char>(0xFF);             // low bits of 8191
  const std::vector<std::uint8_t> s = to_vector(stream);
  const std::vector<std::uint8_t> far = lcec::detail::lzf_decompress(s.data(), s.size(), 8195, "test");
  CHECK(std::string(far.begin(), far.end()) == data + data.substr(0, 3));
}

TEST_CASE("lzf: compress then decompress restores every input exactly") {
  lcec::Random rng(42);
  std::vector<std::vector<std::uint8_t>> inputs;
  for (std::size_t n : {0u, 1u, 2u, 3u, 4u, 31u, 32u, 33u, 64u, 65u, 1000u}) {
    std::vector<std::uint8_t> random(n);
    for (auto& b : random) b = static_cast<std::uint8_t>(rng.next());
    inputs.push_back(random);
  }
  inputs.emplace_back(100000, 0);                    // one long run: many maximal back-references
  std::vector<std::uint8_t> pattern(50000);          // period 7, compressible
  for (std::size_t i = 0; i < pattern.size(); ++i) pattern[i] = static_cast<std::uint8_t>("lidar!!"[i % 7]);
  inputs.push_back(pattern);
  std::vector<std::uint8_t> mixed(200000);           // runs and noise, repeats farther than 8192 bytes
  for (std::size_t i = 0; i < mixed.size(); ++i) mixed[i] = (i / 1000) % 3 == 0 ? static_cast<std::uint8_t>(rng.next()) : static_cast<std::uint8_t>(i % 251);
  inputs.push_back(mixed);

  for (const std::vector<std::uint8_t>& input : inputs) {
    CAPTURE(input.size());
    const std::vector<std::uint8_t> compressed = lcec::detail::lzf_compress(input.data(), input.size());
    CHECK(compressed.size() <= input.size() + (input.size() + 31) / 32);
    const std::vector<std::uint8_t> restored = lcec::detail::lzf_decompress(compressed.data(), compressed.size(), input.size(), "test");
    CHECK(restored == input);
  }
  const std::vector<std::uint8_t> zeros(100000, 0);
  CHECK(lcec::detail::lzf_compress(zeros.data(), zeros.size()).size() < 1500);  // 3 bytes per 264
}

TEST_CASE("lzf: corrupt blocks are reported, never read or written out of bounds") {
  using lcec::detail::LzfStatus;
  const auto status_of = [](const std::vector<std::uint8_t>& in, std::size_t capacity) {
    std::vector<std::uint8_t> out(capacity);
    return lcec::detail::lzf_decompress_into(in.data(), in.size(), out.data(), out.size()).status;
  };
  CHECK(status_of({0x20, 0x00}, 16) == LzfStatus::back_reference_before_start);         // nothing decoded yet
  CHECK(status_of({0x01, 'a', 'b', 0x20, 0x05}, 16) == LzfStatus::back_reference_before_start);  // 6 back, 2 written
  CHECK(status_of({0x03, 'a', 'b', 'c', 'd'}, 2) == LzfStatus::output_overrun);
  CHECK(status_of({0x00, 'a', 0xE0, 0xFF, 0x00}, 100) == LzfStatus::output_overrun);
  CHECK(status_of({0x05, 'a'}, 16) == LzfStatus::truncated_input);  // literal run past the end
  CHECK(status_of({0x00, 'a', 0x20}, 16) == LzfStatus::truncated_input);  // back-reference without its offset
  CHECK(status_of({0x00, 'a', 0xE0}, 16) == LzfStatus::truncated_input);  // long back-reference without its length byte
  CHECK(status_of({0x00, 'a', 0xE0, 0x01}, 16) == LzfStatus::truncated_input);

  std::string message = message_of<lcec::FormatError>([] {
    const std::vector<std::uint8_t> in = {0x20, 0x00};
    (void)lcec::detail::lzf_decompress(in.data(), in.size(), 4, "block 'b.pcd'");
  });
  CHECK(contains(message, "block 'b.pcd'"));
  CHECK(contains(message, "corrupt LZF block"));
  CHECK(contains(message, "before the start"));
  message = message_of<lcec::FormatError>([] {
    const std::vector<std::uint8_t> in = {0x01, 'a', 'b'};
    (void)lcec::detail::lzf_decompress(in.data(), in.size(), 3, "x");
  });
  CHECK(contains(message, "decompressed size mismatch"));

  // Every proper prefix of a valid stream fails (truncated instruction or short output).
  std::vector<std::uint8_t> input(5000);
  for (std::size_t i = 0; i < input.size(); ++i) input[i] = static_cast<std::uint8_t>((i * i) % 17);
  const std::vector<std::uint8_t> compressed = lcec::detail::lzf_compress(input.data(), input.size());
  REQUIRE(compressed.size() > 10);
  int prefixes_rejected = 0;
  for (std::size_t n = 0; n < compressed.size(); ++n) {
    try {
      (void)lcec::detail::lzf_decompress(compressed.data(), n, input.size(), "prefix");
    } catch (const lcec::FormatError&) {
      ++prefixes_rejected;
    }
  }
  CHECK(prefixes_rejected == static_cast<int>(compressed.size()));

  // Garbage: random bytes into exact-size buffers (the sanitizer build catches any overrun).
  lcec::Random rng(1234);
  int ok = 0, failed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<std::uint8_t> garbage(1 + rng.below(300));
    for (auto& b : garbage) b = static_cast<std::uint8_t>(rng.next());
    std::vector<std::uint8_t> out(rng.below(600));
    const lcec::detail::LzfResult result = lcec::detail::lzf_decompress_into(garbage.data(), garbage.size(), out.data(), out.size());
    CHECK(result.output_size <= out.size());
    CHECK(result.input_offset <= garbage.size());
    (result.status == LzfStatus::ok ? ok : failed) += 1;
  }
  CHECK(failed > 0);
  MESSAGE("lzf garbage: " << ok << " decoded, " << failed << " rejected");
}

// ---------------------------------------------------------------------------------------
// PCD round trips

TEST_CASE("pcd: write then read round-trips in every encoding") {
  REQUIRE(host_is_little_endian());
  const std::vector<PointXYZI> cloud = random_cloud(5000, 3);
  for (const PcdEncoding encoding : {PcdEncoding::ascii, PcdEncoding::binary, PcdEncoding::binary_compressed}) {
    CAPTURE(encoding_name(encoding));
    const std::string path = tmp_path(std::string("roundtrip_") + encoding_name(encoding) + ".pcd");
    lcec::write_pcd(path, cloud, encoding);
    CHECK(contains(read_bytes(path), std::string("\nDATA ") + encoding_name(encoding) + "\n"));
    const std::vector<PointXYZI> back = lcec::read_pcd(path);
    REQUIRE(back.size() == cloud.size());
    int mismatches = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const float a[4] = {cloud[i].x, cloud[i].y, cloud[i].z, cloud[i].intensity};
      const float b[4] = {back[i].x, back[i].y, back[i].z, back[i].intensity};
      for (int k = 0; k < 4; ++k) {
        if (std::isnan(a[k])) {
          if (!std::isnan(b[k])) ++mismatches;
        } else if (encoding == PcdEncoding::ascii) {
          // Text: float precision (the writer prints the shortest exact text, so this is
          // in fact exact with std::to_chars).
          if (!(std::abs(a[k] - b[k]) <= std::numeric_limits<float>::epsilon() * std::abs(a[k]))) ++mismatches;
        } else if (!same_bits(a[k], b[k])) {
          ++mismatches;
        }
      }
    }
    CHECK(mismatches == 0);
  }
  // Compression pays off on a realistic cloud (sorted scan-like data).
  std::vector<PointXYZI> scan(20000);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const float angle = static_cast<float>(i) * 0.01f;
    scan[i] = {10.f * std::cos(angle), 10.f * std::sin(angle), -1.7f, static_cast<float>(i % 16)};
  }
  lcec::write_pcd(tmp_path("scan_binary.pcd"), scan, PcdEncoding::binary);
  lcec::write_pcd(tmp_path("scan_compressed.pcd"), scan, PcdEncoding::binary_compressed);
  const std::size_t binary_size = read_bytes(tmp_path("scan_binary.pcd")).size();
  const std::size_t compressed_size = read_bytes(tmp_path("scan_compressed.pcd")).size();
  MESSAGE("scan of 20000 points: binary " << binary_size << " bytes, binary_compressed " << compressed_size << " bytes");
  CHECK(compressed_size < binary_size * 3 / 4);
  const std::vector<PointXYZI> back = lcec::read_pcd(tmp_path("scan_compressed.pcd"));
  REQUIRE(back.size() == scan.size());
  CHECK(same_bits(back[12345].x, scan[12345].x));
  CHECK(back[12345].intensity == scan[12345].intensity);
}

TEST_CASE("pcd: empty clouds and any point type round-trip") {
  for (const PcdEncoding encoding : {PcdEncoding::ascii, PcdEncoding::binary, PcdEncoding::binary_compressed}) {
    CAPTURE(encoding_name(encoding));
    const std::string path = tmp_path(std::string("empty_") + encoding_name(encoding) + ".pcd");
    lcec::write_pcd(path, std::vector<PointXYZI>{}, encoding);
    CHECK(lcec::read_pcd(path).empty());
  }
  const std::vector<Eigen::Vector4f> eigen_cloud = {{1.f, 2.f, 3.f, 4.f}, {-5.f, 6.5f, 7.25f, 200.f}};
  lcec::write_pcd(tmp_path("eigen.pcd"), eigen_cloud, PcdEncoding::binary_compressed);
  const std::vector<PointXYZI> back = lcec::read_pcd(tmp_path("eigen.pcd"));
  REQUIRE(back.size() == 2);
  CHECK(back[1].x == -5.f);
  CHECK(back[1].y == 6.5f);
  CHECK(back[1].z == 7.25f);
  CHECK(back[1].intensity == 200.f);
  const std::vector<Eigen::Vector3d> xyz_only = {{0.5, -0.25, 8.0}};
  lcec::write_pcd(tmp_path("xyz.pcd"), xyz_only, PcdEncoding::ascii);
  const std::vector<PointXYZI> xyz_back = lcec::read_pcd(tmp_path("xyz.pcd"));
  REQUIRE(xyz_back.size() == 1);
  CHECK(xyz_back[0].z == 8.f);
  CHECK(xyz_back[0].intensity == 0.f);
}

// ---------------------------------------------------------------------------------------
// PCD files written by other tools: extra fields, mixed types, no intensity

namespace {

/// Header for FIELDS/SIZE/TYPE/COUNT lines given as strings.
std::string pcd_header(const std::string& fields, const std::string& sizes, const std::string& types, const std::string& counts,
                       std::size_t points, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes + "\nTYPE " + types +
         "\nCOUNT " + counts + "\nWIDTH " + std::to_string(points) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(points) + "\nDATA " + data + "\n";
}

struct MixedPoint {
  std::int8_t flag;          // I1, skipped
  double x;                  // F8
  std::int16_t y;            // I2
  float normal[3];           // F4 COUNT 3, skipped
  std::int32_t z;            // I4
  std::uint8_t intensity;    // U1
  std::uint16_t ring;        // U2, skipped
  double timestamp;          // F8, skipped
  std::int64_t big;          // I8, skipped
  std::uint64_t ubig;        // U8, skipped
};

const char* kMixedFields = "flag x y normal z intensity ring timestamp big ubig";
const char* kMixedSizes = "1 8 2 4 4 1 2 8 8 8";
const char* kMixedTypes = "I F I F I U U F I U";
const char* kMixedCounts = "1 1 1 3 1 1 1 1 1 1";

std::vector<MixedPoint> mixed_points() {
  std::vector<MixedPoint> points;
  for (int i = 0; i < 100; ++i) {
    MixedPoint p{};
    p.flag = static_cast<std::int8_t>(-i);
    p.x = 0.125 * i - 3.0;
    p.y = static_cast<std::int16_t>(-1000 + 37 * i);
    p.normal[0] = 1.f;
    p.normal[1] = -2.f;
    p.normal[2] = 3.f * static_cast<float>(i);
    p.z = -70000 + 1400 * i;
    p.intensity = static_cast<std::uint8_t>(250 - i);
    p.ring = static_cast<std::uint16_t>(i % 64);
    p.timestamp = 1.6e9 + 0.001 * i;
    p.big = -(std::int64_t{1} << 40) - i;
    p.ubig = std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(i);
    points.push_back(p);
  }
  return points;
}

void check_mixed(const std::vector<PointXYZI>& cloud, const std::vector<MixedPoint>& expected) {
  REQUIRE(cloud.size() == expected.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    CAPTURE(i);
    CHECK(cloud[i].x == static_cast<float>(expected[i].x));
    CHECK(cloud[i].y == static_cast<float>(expected[i].y));
    CHECK(cloud[i].z == static_cast<float>(expected[i].z));
    CHECK(cloud[i].intensity == static_cast<float>(expected[i].intensity));
  }
}

/// Record bytes of one field of a MixedPoint (index into kMixedFields order).
void put_field(std::string& out, const MixedPoint& p, int field) {
  switch (field) {
    case 0: put(out, p.flag); break;
    case 1: put(out, p.x); break;
    case 2: put(out, p.y); break;
    case 3: for (float v : p.normal) put(out, v); break;
    case 4: put(out, p.z); break;
    case 5: put(out, p.intensity); break;
    case 6: put(out, p.ring); break;
    case 7: put(out, p.timestamp); break;
    case 8: put(out, p.big); break;
    default: put(out, p.ubig); break;
  }
}

}  // namespace

TEST_CASE("pcd: extra fields of mixed TYPE/SIZE/COUNT are skipped, x y z intensity converted (binary)") {
  REQUIRE(host_is_little_endian());
  const std::vector<MixedPoint> points = mixed_points();
  std::string file = pcd_header(kMixedFields, kMixedSizes, kMixedTypes, kMixedCounts, points.size(), "binary");
  for (const MixedPoint& p : points) {
    for (int f = 0; f < 10; ++f) put_field(file, p, f);
  }
  write_bytes(tmp_path("mixed_binary.pcd"), file);
  check_mixed(lcec::read_pcd(tmp_path("mixed_binary.pcd")), points);
}

TEST_CASE("pcd: extra fields of mixed types in binary_compressed (column-wise, literal-only LZF from the test)") {
  REQUIRE(host_is_little_endian());
  const std::vector<MixedPoint> points = mixed_points();
  std::string columns;
  for (int f = 0; f < 10; ++f) {
    for (const MixedPoint& p : points) put_field(columns, p, f);
  }
  const std::string stream = lzf_literals(columns);
  std::string file = pcd_header(kMixedFields, kMixedSizes, kMixedTypes, kMixedCounts, points.size(), "binary_compressed");
  put(file, static_cast<std::uint32_t>(stream.size()));
  put(file, static_cast<std::uint32_t>(columns.size()));
  file += stream;
  file += std::string(100, '\0');  // trailing bytes after the block (the PJLab file has some) are ignored
  write_bytes(tmp_path("mixed_compressed.pcd"), file);
  check_mixed(lcec::read_pcd(tmp_path("mixed_compressed.pcd")), points);
}

TEST_CASE("pcd: ascii with extra fields, CRLF lines, comments, blank lines and no COUNT line") {
  std::string file =
      "# written by hand\r\nVERSION .7\r\nFIELDS ring x y z intensity t\r\nSIZE 2 4 4 4 1 8\r\nTYPE U F F F U F\r\n"
      "WIDTH 3\r\nHEIGHT 1\r\nPOINTS 3\r\nDATA ascii\r\n"
      "5 1.5 -2.25 3e2 17 1600000000.5\r\n"
      "\r\n"
      "63 nan +4 -0.5 255 0\r\n"
      "0\t-1e-3  7 8 0 1\n";
  write_bytes(tmp_path("ascii_extra.pcd"), file);
  const std::vector<PointXYZI> cloud = lcec::read_pcd(tmp_path("ascii_extra.pcd"));
  REQUIRE(cloud.size() == 3);
  CHECK(cloud[0].x == 1.5f);
  CHECK(cloud[0].y == -2.25f);
  CHECK(cloud[0].z == 300.f);
  CHECK(cloud[0].intensity == 17.f);
  CHECK(std::isnan(cloud[1].x));
  CHECK(cloud[1].y == 4.f);
  CHECK(cloud[1].intensity == 255.f);
  CHECK(cloud[2].x == -1e-3f);
  CHECK(cloud[2].z == 8.f);
}

TEST_CASE("pcd: a file without intensity reads intensity 0 in every encoding") {
  REQUIRE(host_is_little_endian());
  const float xyz[2][3] = {{1.f, 2.f, 3.f}, {-4.f, 5.5f, -6.f}};
  std::string binary = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary");
  for (const auto& p : xyz) {
    for (float v : p) put(binary, v);
  }
  std::string columns;
  for (int k = 0; k < 3; ++k) {
    for (const auto& p : xyz) put(columns, p[k]);
  }
  const std::vector<std::uint8_t> compressed =
      lcec::detail::lzf_compress(reinterpret_cast<const std::uint8_t*>(columns.data()), columns.size());
  std::string packed = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary_compressed");
  put(packed, static_cast<std::uint32_t>(compressed.size()));
  put(packed, static_cast<std::uint32_t>(columns.size()));
  packed.append(compressed.begin(), compressed.end());
  const std::string ascii = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "ascii") + "1 2 3\n-4 5.5 -6\n";
  int index = 0;
  for (const std::string& file : {binary, packed, ascii}) {
    CAPTURE(index);
    const std::string path = tmp_path("no_intensity_" + std::to_string(index++) + ".pcd");
    write_bytes(path, file);
    const std::vector<PointXYZI> cloud = lcec::read_pcd(path);
    REQUIRE(cloud.size() == 2);
    CHECK(cloud[1].x == -4.f);
    CHECK(cloud[1].y == 5.5f);
    CHECK(cloud[1].z == -6.f);
    CHECK(cloud[0].intensity == 0.f);
    CHECK(cloud[1].intensity == 0.f);
  }
}

// ---------------------------------------------------------------------------------------
// Bad input: each error names the file and the problem

TEST_CASE("pcd: bad files raise IoError or FormatError naming the file and the problem") {
  REQUIRE(host_is_little_endian());
  const auto expect_error = [](const std::string& name, const std::string& bytes, bool io_error, const std::string& problem) {
    CAPTURE(name);
    const std::string path = tmp_path(name);
    write_bytes(path, bytes);
    const std::string message = io_error ? message_of<lcec::IoError>([&] { (void)lcec::read_pcd(path); })
                                         : message_of<lcec::FormatError>([&] { (void)lcec::read_pcd(path); });
    CAPTURE(message);
    CHECK(contains(message, path));
    CHECK(contains(message, problem));
  };

  SUBCASE("missing file") {
    const std::string path = tmp_path("does_not_exist.pcd");
    const std::string message = message_of<lcec::IoError>([&] { (void)lcec::read_pcd(path); });
    CHECK(contains(message, path));
    CHECK(contains(message, "cannot open"));
  }
  SUBCASE("a directory") {
    const std::string message = message_of<lcec::IoError>([&] { (void)lcec::read_pcd(LCEC_TEST_TMP_DIR); });
    CHECK(contains(message, "is a directory"));
  }
  SUBCASE("header without x, y or z") {
    expect_error("no_y.pcd", pcd_header("x z intensity", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "1 2 3\n", false,
                 "no 'y' field (FIELDS x z intensity)");
  }
  SUBCASE("POINTS disagrees with WIDTH*HEIGHT") {
    std::string file = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 4, "ascii");
    file.replace(file.find("POINTS 4"), 8, "POINTS 5");
    expect_error("points_vs_width.pcd", file + "1 2 3\n1 2 3\n1 2 3\n1 2 3\n1 2 3\n", false, "POINTS 5 disagrees with WIDTH*HEIGHT = 4*1 = 4");
  }
  SUBCASE("too few data bytes (binary)") {
    std::string file = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 10, "binary");
    file += std::string(12 * 9 + 5, '\0');
    expect_error("short_binary.pcd", file, true, "truncated: DATA binary needs 120 bytes for POINTS 10 but the file has 113");
  }
  SUBCASE("too few data lines (ascii)") {
    expect_error("short_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 3, "ascii") + "1 2 3\n4 5 6\n", true,
                 "truncated: POINTS is 3 but the data has only 2 lines");
  }
  SUBCASE("more data lines than POINTS") {
    expect_error("long_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "1 2 3\n4 5 6\n", false,
                 "more data lines than POINTS = 1 (line 13)");
  }
  SUBCASE("a data line with the wrong number of values") {
    expect_error("ragged_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "ascii") + "1 2 3\n4 5\n", false,
                 "line 13 has 2 values, expected 3");
  }
  SUBCASE("a value that is not a number") {
    expect_error("word_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "1 two 3\n", false,
                 "line 12: 'two' is not a number");
    expect_error("comma_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "1,5 2 3\n", false, "'1,5' is not a number");
  }
  SUBCASE("values beyond float's range (ascii, and F 8 binary)") {
    expect_error("huge_ascii.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "ascii") + "1 2 3\n1 1e39 3\n", false,
                 "line 13: value 1e+39 is outside the float range");
    std::string file = pcd_header("x y z", "8 8 8", "F F F", "1 1 1", 2, "binary");
    const double values[6] = {1, 2, 3, 4, -1e300, 6};
    file.append(reinterpret_cast<const char*>(values), sizeof values);
    expect_error("huge_binary.pcd", file, false, "point 1: value -1e+300 is outside the float range");
    // NaN stays NaN: organised clouds mark missing returns with it.
    std::string with_nan = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "nan 2 3\n";
    write_bytes(tmp_path("nan_ascii.pcd"), with_nan);
    const std::vector<lcec::PointXYZI> cloud = lcec::read_pcd(tmp_path("nan_ascii.pcd"));
    REQUIRE(cloud.size() == 1);
    CHECK(std::isnan(cloud[0].x));
    // Just below float's limit rounds to FLT_MAX and reads.
    write_bytes(tmp_path("max_ascii.pcd"), pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "ascii") + "3.4028235e+38 -3.40282356e38 0\n");
    const std::vector<lcec::PointXYZI> edge = lcec::read_pcd(tmp_path("max_ascii.pcd"));
    REQUIRE(edge.size() == 1);
    CHECK(edge[0].x == std::numeric_limits<float>::max());
    CHECK(edge[0].y == -std::numeric_limits<float>::max());
  }
  SUBCASE("COUNTs asking for more values per line than the data has bytes (ascii)") {
    // 100 fields of the largest COUNT ask for 10^8 values (800 MB) per data line; this used to
    // be allocated before any data was read.
    std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
    for (int f = 0; f < 100; ++f) {
      fields += " extra" + std::to_string(f);
      sizes += " 4";
      types += " F";
      counts += " 1048576";
    }
    expect_error("count_ascii.pcd", pcd_header(fields, sizes, types, counts, 1, "ascii") + "1 2 3\n", false,
                 "the header's COUNTs make 104857603 values per point, but the data has only 6 bytes");
  }
  SUBCASE("unknown DATA") {
    expect_error("lzma.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 1, "binary_lzma"), false,
                 "unknown DATA 'binary_lzma', expected ascii, binary or binary_compressed");
  }
  SUBCASE("unsupported TYPE/SIZE and inconsistent header lines") {
    expect_error("half.pcd", pcd_header("x y z", "2 4 4", "F F F", "1 1 1", 1, "binary"), false, "field 'x' has unsupported TYPE F with SIZE 2");
    expect_error("sizes.pcd", pcd_header("x y z", "4 4", "F F F", "1 1 1", 1, "binary"), false, "SIZE has 2 entries but FIELDS has 3");
    expect_error("count0.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 0 1", 1, "binary"), false, "field 'y' has COUNT 0");
    expect_error("twice.pcd", pcd_header("x y z x", "4 4 4 4", "F F F F", "1 1 1 1", 1, "binary"), false, "FIELDS lists 'x' twice");
    expect_error("neg.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH -3\nDATA ascii\n", false,
                 "WIDTH entry '-3' is not a non-negative integer (line 5)");
  }
  SUBCASE("not a PCD file, or a header without DATA") {
    expect_error("png.pcd", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16), false, "unknown header line '?PNG");
    expect_error("no_data.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n", false, "the header ends without a DATA line");
    expect_error("empty.pcd", "", false, "the header ends without a DATA line");
  }
  SUBCASE("binary_compressed: truncated block, bad sizes, corrupt LZF") {
    const std::string header = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary_compressed");
    std::string columns;
    for (float v : {1.f, 2.f, 3.f, 4.f, 5.f, 6.f}) put(columns, v);
    const std::string good_stream = lzf_literals(columns);
    const auto file = [&](std::uint32_t compressed_size, std::uint32_t uncompressed_size, const std::string& stream) {
      std::string out = header;
      put(out, compressed_size);
      put(out, uncompressed_size);
      return out + stream;
    };
    write_bytes(tmp_path("good_compressed.pcd"), file(static_cast<std::uint32_t>(good_stream.size()), 24, good_stream));
    REQUIRE(lcec::read_pcd(tmp_path("good_compressed.pcd")).size() == 2);  // the template is valid

    expect_error("no_sizes.pcd", header + "abc", true, "truncated: DATA binary_compressed needs 8 bytes of sizes");
    expect_error("short_block.pcd", file(100, 24, good_stream), true,
                 "truncated: compressed_size is 100 bytes but only " + std::to_string(good_stream.size()) + " follow");
    expect_error("wrong_uncompressed.pcd", file(static_cast<std::uint32_t>(good_stream.size()), 28, good_stream), false,
                 "uncompressed_size 28 disagrees with POINTS 2 * point size 12 = 24");
    // A back-reference 5 bytes back after 2 bytes of output.
    expect_error("backref.pcd", file(5, 24, std::string("\x01" "ab" "\x20\x04", 5)), false,
                 "corrupt LZF block: a back-reference points before the start of the output");
    // A literal run of 32 bytes into a 24-byte output.
    expect_error("overrun.pcd", file(33, 24, "\x1f" + std::string(32, 'x')), false, "corrupt LZF block: the stream decodes to more bytes");
    // A valid stream of 20 bytes, 24 declared.
    expect_error("mismatch.pcd", file(21, 24, "\x13" + std::string(20, 'x')), false,
                 "corrupt LZF block: decompressed size mismatch, the stream decodes to 20 bytes but 24 are declared");
    // A literal run cut by the end of the block.
    expect_error("cut_literal.pcd", file(10, 24, good_stream.substr(0, 10)), false, "corrupt LZF block: the stream ends inside an instruction");
    // A declared size no LZF stream of that length can reach (checked before allocating).
    std::string bomb = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 100000000, "binary_compressed");
    put(bomb, std::uint32_t{4});
    put(bomb, std::uint32_t{1200000000});
    expect_error("bomb.pcd", bomb + std::string("\x00" "abc", 4), false, "corrupt LZF block: 4 compressed bytes cannot expand to 1200000000");
  }
}

TEST_CASE("pcd: mutated files either read or throw lcec::Error, never crash") {
  const std::vector<PointXYZI> cloud = random_cloud(300, 11);
  std::vector<std::string> templates;
  for (const PcdEncoding encoding : {PcdEncoding::ascii, PcdEncoding::binary, PcdEncoding::binary_compressed}) {
    const std::string path = tmp_path("fuzz_template.pcd");
    lcec::write_pcd(path, cloud, encoding);
    templates.push_back(read_bytes(path));
  }
  lcec::Random rng(99);
  int read = 0, rejected = 0;
  for (int trial = 0; trial < 600; ++trial) {
    std::string bytes = templates[static_cast<std::size_t>(trial % 3)];
    const int edits = 1 + static_cast<int>(rng.below(8));
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng.below(static_cast<std::uint32_t>(bytes.size()));
      switch (rng.below(3)) {
        case 0: bytes[at] = static_cast<char>(rng.next()); break;
        case 1: bytes.resize(at); break;  // truncate
        default: bytes.insert(at, 1, static_cast<char>(rng.next())); break;
      }
      if (bytes.empty()) bytes = "x";
    }
    const std::string path = tmp_path("fuzz.pcd");
    write_bytes(path, bytes);
    try {
      const std::vector<PointXYZI> back = lcec::read_pcd(path);
      CHECK(back.size() <= 1000000);
      ++read;
    } catch (const lcec::Error& e) {
      CHECK(contains(e.what(), path));
      ++rejected;
    }
  }
  MESSAGE("mutated PCD files: " << read << " read, " << rejected << " rejected");
  CHECK(rejected > 0);
}

TEST_CASE("pcd: write_pcd reports a path it cannot write") {
  const std::string path = std::string(LCEC_TEST_TMP_DIR) + "/no_such_folder/out.pcd";
  const std::string message = message_of<lcec::IoError>([&] { lcec::write_pcd(path, random_cloud(3, 1), PcdEncoding::binary); });
  CHECK(contains(message, path));
  CHECK(contains(message, "cannot open for writing"));
}

// ---------------------------------------------------------------------------------------
// Real data: PJLab OpenCalib sample

TEST_CASE("pjlab: scene_auto (binary_compressed) and scene_manual (ascii) with the OpenCalib calibration" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("pjlab_opencalib");

  // scene_auto: x y intensity ring(U2) timestamp(F8), LZF-compressed.
  const std::string auto_dir = data_path + "/scene_auto";
  const std::vector<PointXYZI> auto_cloud = lcec::read_pcd(auto_dir + "/calib.pcd");
  CHECK(auto_cloud.size() == 85546);
  int finite = 0;
  float max_intensity = 0;
  for (const PointXYZI& p : auto_cloud) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) ++finite;
    max_intensity = std::max(max_intensity, p.intensity);
  }
  CHECK(finite == 85546);
  CHECK(max_intensity > 1.f);  // intensity was read (0..255 in this file), not left at 0
  CHECK(max_intensity <= 255.f);

  const lcec::PinholeCamerad auto_camera = lcec::read_opencalib_intrinsics(auto_dir + "/center_camera-intrinsic.json");
  CHECK(auto_camera.width() == 1920);
  CHECK(auto_camera.height() == 1200);
  CHECK(auto_camera.fx() == doctest::Approx(2117.31));
  CHECK(auto_camera.cy() == doctest::Approx(656.457));
  CHECK(auto_camera.distortion().k3 == doctest::Approx(0.429959));
  CHECK(auto_camera.distortion().p2 == doctest::Approx(-0.00419933));
  const lcec::Isometry3d auto_T = lcec::read_opencalib_extrinsics(auto_dir + "/top_center_lidar-to-center_camera-extrinsic.json");
  CHECK(auto_T.translation().z() == doctest::Approx(-0.551037).epsilon(1e-6));
  CHECK(auto_T.linear()(2, 0) == doctest::Approx(0.999905).epsilon(1e-4));
  const int auto_in_image = count_in_image(auto_cloud, auto_camera, auto_T);
  MESSAGE("scene_auto: " << auto_in_image << " of " << auto_cloud.size() << " points with z > 0 inside 1920x1200");
  CHECK(auto_in_image >= 9000);
  CHECK(auto_in_image <= 13000);  // an independent script measured 10.0k-12.7k

  // scene_manual: ascii; its json says 1080 high but the image is 1200.
  const std::string manual_dir = data_path + "/scene_manual";
  const std::vector<PointXYZI> manual_cloud = lcec::read_pcd(manual_dir + "/0.pcd");
  CHECK(manual_cloud.size() == 78238);
  CHECK(manual_cloud[0].x == doctest::Approx(21.647913));  // first data line: 21.647913 0.19822195 -1.8524752 11
  CHECK(manual_cloud[0].intensity == 11.f);
  const std::string manual_intrinsics = manual_dir + "/center_camera-intrinsic.json";
  CHECK(lcec::read_opencalib_intrinsics(manual_intrinsics).height() == 1080);
  const lcec::PinholeCamerad manual_camera = lcec::read_opencalib_intrinsics(manual_intrinsics, 0, 1200);
  CHECK(manual_camera.width() == 1920);
  CHECK(manual_camera.height() == 1200);
  CHECK(manual_camera.distortion().k3 == 0.0);  // 4 coefficients in this file
  const lcec::Isometry3d manual_T = lcec::read_opencalib_extrinsics(manual_dir + "/top_center_lidar-to-center_camera-extrinsic.json");
  const int manual_in_image = count_in_image(manual_cloud, manual_camera, manual_T);
  MESSAGE("scene_manual: " << manual_in_image << " of " << manual_cloud.size() << " points with z > 0 inside 1920x1200");
  CHECK(manual_in_image > 0);
}

TEST_CASE("pjlab: the real clouds round-trip through write_pcd in every encoding" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("pjlab_opencalib");
  const std::vector<PointXYZI> cloud = lcec::read_pcd(data_path + "/scene_auto/calib.pcd");
  REQUIRE(cloud.size() == 85546);
  for (const PcdEncoding encoding : {PcdEncoding::ascii, PcdEncoding::binary, PcdEncoding::binary_compressed}) {
    CAPTURE(encoding_name(encoding));
    const std::string path = tmp_path(std::string("scene_auto_") + encoding_name(encoding) + ".pcd");
    lcec::write_pcd(path, cloud, encoding);
    const std::vector<PointXYZI> back = lcec::read_pcd(path);
    REQUIRE(back.size() == cloud.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (!same_bits(cloud[i].x, back[i].x) || !same_bits(cloud[i].y, back[i].y) || !same_bits(cloud[i].z, back[i].z) ||
          !same_bits(cloud[i].intensity, back[i].intensity)) {
        ++differ;
      }
    }
    CHECK(differ == 0);  // shortest round-trip text makes even ascii exact
  }
}
