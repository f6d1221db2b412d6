// Tests of lcec/io/lidar_bin.hpp: the KITTI and nuScenes float32 scan readers, on files
// written here (exact values, every error path) and on the real scans of ../shared/data.

#include "lcec/io/lidar_bin.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <doctest/doctest.h>
#include <dirent.h>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "test_data.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

std::string tmp_path(const std::string& name) { return std::string(LCEC_TEST_TMP_DIR) + "/lidar_bin_" + name; }

// Writes the floats as little-endian float32 (the host is checked to be little-endian in
// the first test case), plus `extra_bytes` zero bytes to break the record size.
std::string write_floats(const std::string& name, const std::vector<float>& values, std::size_t extra_bytes = 0) {
  const std::string path = tmp_path(name);
  std::vector<char> bytes(values.size() * sizeof(float) + extra_bytes, 0);
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), values.size() * sizeof(float));
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  REQUIRE_MESSAGE(out.good(), "cannot write " << path);
  return path;
}

std::vector<std::string> files_in(const std::string& folder, const std::string& suffix) {
  std::vector<std::string> files;
  if (DIR* dir = ::opendir(folder.c_str())) {
    while (const dirent* entry = ::readdir(dir)) {
      const std::string name = entry->d_name;
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        files.push_back(folder + "/" + name);
      }
    }
    ::closedir(dir);
  }
  return files;
}

long file_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  return static_cast<long>(in.tellg());
}

}  // namespace

TEST_CASE("read_velodyne_bin returns every record exactly, in file order") {
  REQUIRE_MESSAGE(lcec::detail::host_is_little_endian(), "these tests write the test files in host order");
  const std::vector<float> values = {1.5f, -2.25f, 3.0f, 0.5f,        //
                                     -1e6f, 1e6f, 1e-30f, 0.0f,       //
                                     0.125f, 7.0f, -0.0f, 1.0f};
  const std::string path = write_floats("three.bin", values);
  const std::vector<lcec::PointXYZI> cloud = lcec::read_velodyne_bin(path);
  REQUIRE(cloud.size() == 3);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    CAPTURE(i);
    CHECK(cloud[i].x == values[4 * i + 0]);
    CHECK(cloud[i].y == values[4 * i + 1]);
    CHECK(cloud[i].z == values[4 * i + 2]);
    CHECK(cloud[i].intensity == values[4 * i + 3]);
  }
}

TEST_CASE("load_le_float decodes little-endian bytes whatever the host order") {
  // 1.5f is 0x3FC00000: little-endian bytes 00 00 C0 3F.
  const std::uint8_t bytes[4] = {0x00, 0x00, 0xC0, 0x3F};
  CHECK(lcec::detail::load_le_float(bytes, lcec::detail::host_is_little_endian()) == 1.5f);
}

TEST_CASE("read_nuscenes_bin returns points and rings") {
  const std::vector<float> values = {1.0f, 2.0f, 3.0f, 200.0f, 0.0f,  //
                                     -4.0f, 5.5f, -6.0f, 0.0f, 31.0f};
  const std::string path = write_floats("two.pcd.bin", values);
  std::vector<std::uint16_t> rings;
  const std::vector<lcec::PointXYZI> cloud = lcec::read_nuscenes_bin(path, &rings);
  REQUIRE(cloud.size() == 2);
  REQUIRE(rings.size() == 2);
  CHECK(cloud[0].x == 1.0f);
  CHECK(cloud[0].intensity == 200.0f);
  CHECK(cloud[1].y == 5.5f);
  CHECK(cloud[1].z == -6.0f);
  CHECK(rings[0] == 0);
  CHECK(rings[1] == 31);
  CHECK(lcec::read_nuscenes_bin(path).size() == 2);  // rings are optional
}

TEST_CASE("missing file or a folder: IoError naming the path") {
  const std::string missing = tmp_path("does_not_exist.bin");
  const std::string message = message_of<lcec::IoError>([&] { lcec::read_velodyne_bin(missing); });
  CHECK_MESSAGE(contains(message, missing), message);
  CHECK_MESSAGE(contains(message, "cannot open"), message);
  CHECK_THROWS_WITH_AS(lcec::read_nuscenes_bin(missing), doctest::Contains(missing.c_str()), lcec::IoError);
  const std::string folder = LCEC_TEST_TMP_DIR;
  CHECK_THROWS_WITH_AS(lcec::read_velodyne_bin(folder), doctest::Contains("is a directory"), lcec::IoError);
}

TEST_CASE("a size that is not a multiple of the point size: FormatError naming file, size and point size") {
  SUBCASE("KITTI: 2 points + 4 bytes") {
    const std::string path = write_floats("truncated.bin", std::vector<float>(8, 1.0f), 4);
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_velodyne_bin(path); });
    CHECK_MESSAGE(contains(message, path), message);
    CHECK_MESSAGE(contains(message, "size 36 bytes"), message);
    CHECK_MESSAGE(contains(message, "16-byte point"), message);
  }
  SUBCASE("KITTI: 5 floats") {
    const std::string path = write_floats("five_floats.bin", std::vector<float>(5, 1.0f));
    CHECK_THROWS_WITH_AS(lcec::read_velodyne_bin(path), doctest::Contains("size 20 bytes is not a multiple of the 16-byte point"),
                         lcec::FormatError);
  }
  SUBCASE("nuScenes: a KITTI file of 3 points (48 bytes) is not 20-byte records") {
    const std::string path = write_floats("kitti_as_nuscenes.pcd.bin", std::vector<float>(12, 1.0f));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_nuscenes_bin(path); });
    CHECK_MESSAGE(contains(message, path), message);
    CHECK_MESSAGE(contains(message, "size 48 bytes"), message);
    CHECK_MESSAGE(contains(message, "20-byte point"), message);
  }
}

TEST_CASE("an empty scan is an error") {
  const std::string path = write_floats("empty.bin", {});
  const std::string message = message_of<lcec::FormatError>([&] { lcec::read_velodyne_bin(path); });
  CHECK_MESSAGE(contains(message, path), message);
  CHECK_MESSAGE(contains(message, "contains no points"), message);
  CHECK_THROWS_WITH_AS(lcec::read_nuscenes_bin(path), doctest::Contains("contains no points"), lcec::FormatError);
}

TEST_CASE("a non-finite value: FormatError naming the file and the first bad point") {
  std::vector<float> values(4 * 5, 1.0f);
  values[4 * 3 + 2] = std::numeric_limits<float>::quiet_NaN();  // point 3, z
  values[4 * 4 + 0] = std::numeric_limits<float>::infinity();   // point 4: not the first
  const std::string path = write_floats("nan.bin", values);
  const std::string message = message_of<lcec::FormatError>([&] { lcec::read_velodyne_bin(path); });
  CHECK_MESSAGE(contains(message, path), message);
  CHECK_MESSAGE(contains(message, "point 3 (of 5) has a non-finite z"), message);

  std::vector<float> nuscenes(5 * 2, 0.0f);
  nuscenes[5 * 1 + 3] = -std::numeric_limits<float>::infinity();  // point 1, intensity
  const std::string nuscenes_path = write_floats("inf.pcd.bin", nuscenes);
  CHECK_THROWS_WITH_AS(lcec::read_nuscenes_bin(nuscenes_path), doctest::Contains("point 1 (of 2) has a non-finite intensity"),
                       lcec::FormatError);
}

TEST_CASE("nuScenes: a ring that is not a whole number in [0, 65535] is an error") {
  for (const float bad_ring : {1.5f, -1.0f, 70000.0f}) {
    CAPTURE(bad_ring);
    std::vector<float> values(5 * 3, 0.0f);
    values[5 * 2 + 4] = bad_ring;
    const std::string path = write_floats("bad_ring.pcd.bin", values);
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_nuscenes_bin(path); });
    CHECK_MESSAGE(contains(message, path), message);
    CHECK_MESSAGE(contains(message, "point 2 has ring"), message);
  }
}

TEST_CASE("real KITTI scans: every record read, reflectance in [0, 1]" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  std::vector<std::string> scans = files_in(data_path + "/velodyne_points/data", ".bin");
  const std::vector<std::string> more_scans = files_in(::lcec::test::data_dir() + "/kitti360_2013_05_28/velodyne_points/data", ".bin");
  const std::vector<std::string> object_scans = files_in(::lcec::test::data_dir() + "/kitti_object/training/velodyne", ".bin");
  scans.insert(scans.end(), more_scans.begin(), more_scans.end());
  scans.insert(scans.end(), object_scans.begin(), object_scans.end());
  REQUIRE(scans.size() >= 10);
  for (const std::string& scan : scans) {
    CAPTURE(scan);
    const std::vector<lcec::PointXYZI> cloud = lcec::read_velodyne_bin(scan);
    CHECK(static_cast<long>(cloud.size()) * 16 == file_size(scan));
    CHECK(cloud.size() > 100000);  // HDL-64E: 112k-123k points a scan in these drives
    float min_reflectance = 1e9f, max_reflectance = -1e9f, max_range = 0.0f;
    for (const lcec::PointXYZI& p : cloud) {
      min_reflectance = std::min(min_reflectance, p.intensity);
      max_reflectance = std::max(max_reflectance, p.intensity);
      max_range = std::max(max_range, std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z));
    }
    CHECK(min_reflectance >= 0.0f);
    CHECK(max_reflectance <= 1.0f);
    CHECK(max_range > 20.0f);   // a real outdoor scan, not zeros
    CHECK(max_range < 200.0f);  // HDL-64E range is ~120 m: larger means a misread
  }
  MESSAGE("read " << scans.size() << " KITTI-format scans");
}

TEST_CASE("real nuScenes sweep: 34,688 points, 32 rings, intensity in [0, 255]" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("nuscenes_mini_sample");
  const std::vector<std::string> sweeps = files_in(data_path + "/LIDAR_TOP", ".pcd.bin");
  REQUIRE(sweeps.size() == 1);
  std::vector<std::uint16_t> rings;
  const std::vector<lcec::PointXYZI> cloud = lcec::read_nuscenes_bin(sweeps[0], &rings);
  CHECK(cloud.size() == 34688);  // data README
  REQUIRE(rings.size() == cloud.size());
  std::vector<int> per_ring(32, 0);
  float max_intensity = 0.0f, min_intensity = 1e9f;
  std::size_t out_of_range_rings = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (rings[i] < 32) {  // HDL-32E
      ++per_ring[rings[i]];
    } else {
      ++out_of_range_rings;
    }
    max_intensity = std::max(max_intensity, cloud[i].intensity);
    min_intensity = std::min(min_intensity, cloud[i].intensity);
  }
  CHECK(out_of_range_rings == 0);
  for (int ring = 0; ring < 32; ++ring) {
    CAPTURE(ring);
    CHECK(per_ring[static_cast<std::size_t>(ring)] > 0);
  }
  CHECK(min_intensity >= 0.0f);
  CHECK(max_intensity <= 255.0f);
  CHECK(max_intensity > 1.0f);  // 0..255 scale, not KITTI's 0..1
}
