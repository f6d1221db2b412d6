// Writes the fuzzers' seed corpora, tests/fuzz/corpus/<harness>/: small valid files of each
// format (made up here, none taken from a data set) and the regression inputs regress-<n>-*
// of issue 16. The corpora are committed; rerun this after changing it (it leaves the other
// files alone: the unnumbered regress-* inputs are the fuzzers' own finds, kept as found):
//   cmake --build build/fuzz --target fuzz_make_corpus && build/fuzz/tests/fuzz/fuzz_make_corpus tests/fuzz/corpus

#include <stb_image_write.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "lcec/io/pcd.hpp"

namespace {

namespace fs = std::filesystem;

void write_file(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

/// Appends v's bytes in host order: little-endian hosts only, as PCD and the .bin scans are.
template <class T>
void put(std::string& out, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  out.append(bytes, sizeof(T));
}

std::string pcd_header(const std::string& fields, const std::string& size, const std::string& type, const std::string& count, int width,
                       int height, const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " +
         count + "\nWIDTH " + std::to_string(width) + "\nHEIGHT " + std::to_string(height) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(width * height) + "\nDATA " + data + "\n";
}

void pcd_corpus(const fs::path& dir) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<lcec::PointXYZI> cloud = {{1.5f, -2.25f, 0.5f, 12}, {10, 0, -1.75f, 255}, {nan, nan, nan, 0}, {-3, 4, 1e-3f, 7}};
  // write_pcd's own output in its three encodings.
  lcec::write_pcd((dir / "ascii.pcd").string(), cloud, lcec::PcdEncoding::ascii);
  lcec::write_pcd((dir / "binary.pcd").string(), cloud, lcec::PcdEncoding::binary);
  lcec::write_pcd((dir / "binary_compressed.pcd").string(), cloud, lcec::PcdEncoding::binary_compressed);

  // Other writers' layouts: every TYPE and SIZE, a COUNT > 1, an organised cloud.
  std::string mixed = pcd_header("x y z intensity ring time", "8 8 8 1 2 4", "F F F U U I", "1 1 1 1 1 2", 3, 1, "binary");
  for (int i = 0; i < 3; ++i) {
    put<double>(mixed, 0.5 * i);
    put<double>(mixed, -1.0 * i);
    put<double>(mixed, 2.0);
    put<std::uint8_t>(mixed, static_cast<std::uint8_t>(100 + i));
    put<std::uint16_t>(mixed, static_cast<std::uint16_t>(i));
    put<std::int32_t>(mixed, -i);
    put<std::int32_t>(mixed, 1000 * i);
  }
  write_file(dir / "binary_mixed_types.pcd", mixed);
  write_file(dir / "ascii_organised.pcd", pcd_header("x y z rgb", "4 4 4 4", "F F F F", "1 1 1 1", 2, 2, "ascii") +
                                              "0 0 1 4.2108e+06\nnan nan nan 0\n1 2 3 4.2108e+06\n-1 -2 3.5 0\n");
  write_file(dir / "ascii_no_intensity_crlf.pcd",
             "VERSION .7\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nCOUNT 1 1 1\r\nWIDTH 2\r\nHEIGHT 1\r\nPOINTS 2\r\nDATA ascii\r\n"
             "1 2 3\r\n4 5 6\r\n");

  // Regressions: a COUNT asking for 1e8 values a line with a tiny data section, and values
  // that do not round to a finite float.
  write_file(dir / "regress-4-ascii-huge-count.pcd", pcd_header("x y z", "4 4 4", "F F F", "100000000 1 1", 1, 1, "ascii") + "1 2 3\n");
  std::string f8 = pcd_header("x y z", "8 8 8", "F F F", "1 1 1", 2, 1, "binary");
  for (const double v : {1.0, 2.0, 3.0, 1e300, -1e300, 6.0}) put<double>(f8, v);
  write_file(dir / "regress-6-binary-f8-beyond-float.pcd", f8);
  write_file(dir / "regress-6-ascii-1e39.pcd", pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, 1, "ascii") + "1 2 3\n1 1e39 3\n");
}

void lidar_bin_corpus(const fs::path& dir) {
  std::string kitti, nuscenes;
  for (int i = 0; i < 6; ++i) {
    for (const float v : {0.5f * static_cast<float>(i), -1.25f, 1.5f, 0.25f}) put<float>(kitti, v);
  }
  for (int i = 0; i < 4; ++i) {
    for (const float v : {3.0f, static_cast<float>(i), -1.75f, 40.0f, static_cast<float>(2 * i)}) put<float>(nuscenes, v);
  }
  write_file(dir / "kitti_velodyne.bin", kitti);
  write_file(dir / "nuscenes_lidar_top.pcd.bin", nuscenes);
}

/// A fuzz_kitti input: the reader selector byte, then one file or two split by a NUL.
std::string kitti_input(int reader, int camera_index, const std::string& first, const std::string& second = {}) {
  std::string input(1, static_cast<char>(reader | camera_index << 2));
  input += first;
  if (!second.empty()) input += '\0' + second;
  return input;
}

void kitti_corpus(const fs::path& dir) {
  const std::string k = "700 0 620 0 700 185 0 0 1";
  const std::string p0 = "7.0e+02 0 6.2e+02 0 0 7.0e+02 1.85e+02 0 0 0 1 0";
  const std::string p2 = "7.0e+02 0 6.2e+02 4.2e+01 0 7.0e+02 1.85e+02 0.2 0 0 1 2.7e-03";
  const std::string rect = "0.9999 0.0099 -0.0074 -0.0099 0.9999 -0.0043 0.0074 0.0042 0.9999";
  const std::string tr = "0.0075 -0.9999 -0.0006 -0.0041 0.0148 0.0007 -0.9999 -0.0763 0.9999 0.0075 0.0148 -0.2718";
  std::string cam_to_cam = "calib_time: 01-Jan-2020 12:00:00\ncorner_dist: 9.950000e-02\n";
  for (const char* n : {"00", "02"}) {
    const std::string& p = std::string(n) == "00" ? p0 : p2;
    cam_to_cam += std::string("S_") + n + ": 1392 512\nK_" + n + ": " + k + "\nD_" + n + ": -0.37 0.2 0.001 0.0007 -0.07\nS_rect_" + n +
                  ": 1.242e+03 3.75e+02\nR_rect_" + n + ": " + rect + "\nP_rect_" + n + ": " + p + "\n";
  }
  const std::string velo_to_cam = "calib_time: 01-Jan-2020 12:00:00\nR: 0.0075 -0.9999 -0.0006 0.0148 0.0007 -0.9999 0.9999 0.0075 0.0148\n"
                                  "T: -0.0041 -0.0763 -0.2718\ndelta_f: 0 0\ndelta_c: 0 0\n";
  write_file(dir / "raw_camera2", kitti_input(0, 2, cam_to_cam, velo_to_cam));
  write_file(dir / "raw_camera0_crlf", kitti_input(0, 0, "P_rect_00: " + p0 + "\r\nR_rect_00: 1 0 0 0 1 0 0 0 1\r\nS_rect_00: 1242 375\r\n",
                                                   "R: 1 0 0 0 1 0 0 0 1\r\nT: 0 0 0\r\n"));
  write_file(dir / "kitti360",
             kitti_input(1, 0, "S_rect_00: 1.408e+03 3.76e+02\nR_rect_00: " + rect + "\nP_rect_00: 5.5e+02 0 6.8e+02 0 0 5.5e+02 2.4e+02 0 0 0 1 0\n",
                         "0.04 -0.03 0.998 1.5\n-0.999 -0.01 0.04 -0.02\n0.01 -0.999 -0.03 -0.01\n"));
  std::string object;
  for (int i = 0; i < 4; ++i) object += "P" + std::to_string(i) + ": " + (i == 0 ? p0 : p2) + "\n";
  write_file(dir / "object_camera2", kitti_input(2, 2, object + "R0_rect: " + rect + "\nTr_velo_to_cam: " + tr + "\nTr_imu_to_velo: " + tr + "\n"));
  write_file(dir / "odometry_camera0", kitti_input(3, 0, object + "Tr: " + tr + "\n"));

  // Regression: finite on their own, a 45 deg R_rect_00 turns T (1.7e308, 1.7e308, 0) into (0, inf, 0).
  const std::string turned = "0.7071067811865476 -0.7071067811865476 0 0.7071067811865476 0.7071067811865476 0 0 0 1";
  write_file(dir / "regress-5-huge-translation-rotated-rect",
             kitti_input(0, 2, "S_rect_02: 1242 375\nR_rect_00: " + turned + "\nP_rect_02: " + p2 + "\n",
                         "R: 1 0 0 0 1 0 0 0 1\nT: 1.7e308 1.7e308 0\n"));
  write_file(dir / "regress-5-huge-translation-rotated-r0-rect",
             kitti_input(2, 2, object + "R0_rect: " + turned + "\nTr_velo_to_cam: 1 0 0 1.7e308 0 1 0 1.7e308 0 0 1 0\n"));
}

void json_corpora(const fs::path& dir) {
  const std::string intrinsics =
      R"({"center_camera-intrinsic": {"sensor_name": "center_camera", "target_sensor_name": "center_camera", "device_type": "camera",
  "param_type": "intrinsic", "param": {"img_dist_w": 1920, "img_dist_h": 1080,
    "cam_K": {"rows": 3, "cols": 3, "type": 6, "continuous": true, "data": [[2000.5, 0, 960.25], [0, 2001, 540.75], [0, 0, 1]]},
    "cam_dist": {"rows": 1, "cols": 5, "type": 6, "continuous": true, "data": [[-0.25, 0.1, 0.001, -0.0005, 0]]}}}}
)";
  const std::string extrinsics = R"({"top_center_lidar-to-center_camera-extrinsic": {"sensor_name": "top_center_lidar",
  "target_sensor_name": "center_camera", "device_type": "relational", "param_type": "extrinsic", "param": {"time_lag": 0,
    "sensor_calib": {"rows": 4, "cols": 4, "type": 6, "continuous": true,
      "data": [[0, -1, 0, 0.05], [0, 0, -1, -0.3], [1, 0, 0, -0.12], [0, 0, 0, 1]]}}}}
)";
  write_file(dir / "opencalib" / "intrinsics.json", intrinsics);
  write_file(dir / "opencalib" / "extrinsics.json", extrinsics);
  write_file(dir / "opencalib" / "flat_data_root_param.json",
             R"({"param": {"img_dist_w": 640, "img_dist_h": 480, "cam_K": {"rows": 3, "cols": 3, "data": [500, 0, 320, 0, 500, 240, 0, 0, 1]},
  "cam_dist": [0.01, 0, 0, 0], "sensor_calib": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}
)");

  write_file(dir / "nuscenes" / "calibration.json", R"({"lidar_file": "LIDAR_TOP/sweep.pcd.bin", "image_size_wh": [1600, 900],
  "cameras": {
    "CAM_FRONT": {"image_file": "CAM_FRONT/frame.jpg", "K": [[1266.4, 0, 816.3], [0, 1266.4, 491.5], [0, 0, 1]],
      "distortion": "none, the images are undistorted",
      "T_cam_lidar_static": [[0, -1, 0, 0], [0, 0, -1, -0.3], [1, 0, 0, -0.5], [0, 0, 0, 1]],
      "T_cam_lidar_mmdet3d_time_compensated": [[0, -1, 0, 0.01], [0, 0, -1, -0.3], [1, 0, 0, -0.5], [0, 0, 0, 1]]},
    "CAM_BACK": {"image_file": "/data/CAM_BACK/frame.jpg", "image_size_wh": [1600, 900],
      "K": [[809.2, 0, 829.2], [0, 809.2, 481.8], [0, 0, 1]], "distortion": [0, 0, 0, 0, 0],
      "T_cam_lidar_static": [[0, 1, 0, 0], [0, 0, -1, -0.3], [-1, 0, 0, -1], [0, 0, 0, 1]],
      "T_cam_lidar_mmdet3d_time_compensated": [[0, 1, 0, 0], [0, 0, -1, -0.3], [-1, 0, 0, -1], [0, 0, 0, 1]]}}}
)");

  write_file(dir / "sequence" / "list.txt", "# cloud image [T_world_lidar]\nclouds/0001.pcd images/0001.png\n\n"
                                            "clouds/0002.pcd\timages/0002.png 1 0 0 0.52 0 1 0 0.01 0 0 1 0\r\n"
                                            "/abs/0003.pcd /abs/0003.jpg 0 -1 0 1 1 0 0 2 0 0 1 3 0 0 0 1\n");
  write_file(dir / "sequence" / "array.json", R"([{"cloud": "c/1.pcd", "image": "i/1.png", "pose": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]},
 {"cloud": "c/2.pcd", "image": "i/2.png", "pose": [1, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], "note": "ignored"}]
)");
  write_file(dir / "sequence" / "frames.json", "\xEF\xBB\xBF{\"frames\": [{\"cloud\": \"a.pcd\", \"image\": \"a.png\"}]}\n");

  write_file(dir / "camera_info" / "camera_info.yaml", R"(image_width: 1242
image_height: 375
camera_name: "front"
camera_matrix:
  rows: 3
  cols: 3
  data: [700, 0, 620.5, 0, 701, 187.25, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.01, 0.001,
         -0.002, 0]   # k1 k2 p1 p2 k3
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
)");
  write_file(dir / "camera_info" / "rational.yaml",
             "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\ndistortion_model: rational_polynomial\n"
             "distortion_coefficients:\n  data: [0.1, 0, 0, 0, 0, 0, 0, 0]\n");
  write_file(dir / "camera_info" / "intrinsics.txt", "# K\n700 0 620.5\n0, 701, 187.25\n0 0 1\n-0.1 0.01 0.001 -0.002   # k1 k2 p1 p2\n");
  write_file(dir / "camera_info" / "opencalib.json", intrinsics);
}

/// The bytes of an stb_image_write encoding: `encode(sink, context)` makes the
/// stbi_write_*_to_func call.
template <class Encode>
std::string stb_encoded(Encode&& encode) {
  std::string bytes;
  const auto sink = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  if (encode(+sink, &bytes) == 0) throw std::runtime_error("stb_image_write failed");
  return bytes;
}

void image_corpus(const fs::path& dir) {
  const int w = 8, h = 6;
  std::vector<std::uint8_t> rgba(w * h * 4);
  for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = static_cast<std::uint8_t>(i * 37 % 251);
  const std::uint8_t* pixels = rgba.data();
  write_file(dir / "rgb.png", stb_encoded([&](auto sink, void* out) { return stbi_write_png_to_func(sink, out, w, h, 3, pixels, w * 3); }));
  write_file(dir / "grey_alpha.png", stb_encoded([&](auto sink, void* out) { return stbi_write_png_to_func(sink, out, w, h, 2, pixels, w * 2); }));
  write_file(dir / "rgb.jpg", stb_encoded([&](auto sink, void* out) { return stbi_write_jpg_to_func(sink, out, w, h, 3, pixels, 90); }));
  write_file(dir / "grey.jpg", stb_encoded([&](auto sink, void* out) { return stbi_write_jpg_to_func(sink, out, w, h, 1, pixels, 75); }));
  write_file(dir / "rgba.bmp", stb_encoded([&](auto sink, void* out) { return stbi_write_bmp_to_func(sink, out, w, h, 4, pixels); }));
  write_file(dir / "rgb_rle.tga", stb_encoded([&](auto sink, void* out) { return stbi_write_tga_to_func(sink, out, w, h, 3, pixels); }));
  std::vector<float> radiance(w * h * 3);
  for (std::size_t i = 0; i < radiance.size(); ++i) radiance[i] = static_cast<float>(i) * 0.125f;
  write_file(dir / "rgb.hdr", stb_encoded([&](auto sink, void* out) { return stbi_write_hdr_to_func(sink, out, w, h, 3, radiance.data()); }));
  write_file(dir / "rgb.ppm", "P6\n# comment\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n" +
                                  std::string(reinterpret_cast<const char*>(pixels), w * h * 3));
  write_file(dir / "grey.pgm", "P5 " + std::to_string(w) + " " + std::to_string(h) + " 255\n" +
                                   std::string(reinterpret_cast<const char*>(pixels), w * h));

  // Regression 1: a valid 16-bit grey PGM (big-endian samples), 64x64.
  std::string pgm16 = "P5\n64 64\n65535\n";
  for (int i = 0; i < 64 * 64; ++i) {
    pgm16 += static_cast<char>(i >> 8 & 0xff);
    pgm16 += static_cast<char>(i * 13 & 0xff);
  }
  write_file(dir / "regress-1-pgm-16bit-64x64.pgm", pgm16);

  // Regression 2: SOI, then a DHT whose 16 code counts (17 each) sum to 272 > 256 symbols,
  // with 89 of them present, then EOI: 114 bytes.
  std::string jpeg = "\xFF\xD8\xFF\xC4";
  const int values = 89;
  put<std::uint8_t>(jpeg, 0);  // segment length, big-endian
  put<std::uint8_t>(jpeg, static_cast<std::uint8_t>(2 + 1 + 16 + values));
  put<std::uint8_t>(jpeg, 0x00);  // DC table 0
  jpeg += std::string(16, '\x11');
  for (int i = 0; i < values; ++i) put<std::uint8_t>(jpeg, static_cast<std::uint8_t>(i));
  jpeg += "\xFF\xD9";
  write_file(dir / "regress-2-jpeg-dht-counts-over-256.jpg", jpeg);

  // Regression 3: an uncompressed 24-bit TGA header saying 17994x17993, and 28 bytes of pixels.
  std::string tga(18, '\0');
  tga[2] = 2;  // uncompressed true colour
  tga[12] = static_cast<char>(17994 & 0xff);
  tga[13] = static_cast<char>(17994 >> 8);
  tga[14] = static_cast<char>(17993 & 0xff);
  tga[15] = static_cast<char>(17993 >> 8);
  tga[16] = 24;
  tga += std::string(28, '\x7f');
  write_file(dir / "regress-3-tga-17994x17993.tga", tga);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s tests/fuzz/corpus\n", argv[0]);
    return 2;
  }
  const fs::path corpus = argv[1];
  for (const char* harness : {"pcd", "lidar_bin", "kitti", "opencalib", "nuscenes", "sequence", "camera_info", "image"}) {
    fs::create_directories(corpus / harness);
  }
  pcd_corpus(corpus / "pcd");
  lidar_bin_corpus(corpus / "lidar_bin");
  kitti_corpus(corpus / "kitti");
  json_corpora(corpus);
  image_corpus(corpus / "image");
  return 0;
}
