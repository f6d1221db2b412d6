// Tests of lcec/io/kitti.hpp and lcec/io/detail/calib_text.hpp: the calibration parser,
// the KITTI raw / KITTI-360 / object / odometry ground truth checked by projecting the real
// scans of ../shared/data, the folder layouts open_kitti_raw and open_kitti360 accept, and
// every error path.
//
// Tolerances: the extrinsics are compared with an independent reference (the files' matrices
// multiplied as the data README says, read here with an istringstream) to 0.01 px over every
// imaged point (lcec projects the files' 7-digit rotations onto SO(3): ~1e-6 rad, 1e-3 px at
// 80 m) and to 1e-9 where two readers see the same numbers.

#include "lcec/io/kitti.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <doctest/doctest.h>
#include <stb_image_write.h>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "lcec/io/image_io.hpp"
#include "lcec/io/lidar_bin.hpp"
#include "test_data.hpp"
#include "test_helpers.hpp"

namespace fs = std::filesystem;

namespace {

using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::write_text;

// A fresh, empty folder under the test tmp dir.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(LCEC_TEST_TMP_DIR) / ("kitti_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The text with the line starting with `key + ":"` replaced by `replacement` (dropped when
// empty). Fails when the key is absent.
std::string replace_line(const std::string& text, const std::string& key, const std::string& replacement) {
  std::istringstream in(text);
  std::string out, line;
  bool found = false;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      found = true;
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += line + "\n";
    }
  }
  REQUIRE_MESSAGE(found, "key " << key << " not in the text");
  return out;
}

// --- an independent reference: the README's recipe, on numbers read with istringstream ---

// Numbers after "key:" in a file (empty key: the first line), row-major into Rows x Cols.
template <int Rows, int Cols>
Eigen::Matrix<double, Rows, Cols> reference_matrix(const fs::path& file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    if (!key.empty()) {
      std::string head;
      fields >> head;
      if (head != key + ":") continue;
    }
    Eigen::Matrix<double, Rows, Cols> M;
    for (int r = 0; r < Rows; ++r) {
      for (int c = 0; c < Cols; ++c) fields >> M(r, c);
    }
    REQUIRE_MESSAGE(!fields.fail(), "reference reader: bad values for " << key << " in " << file.string());
    return M;
  }
  FAIL("reference reader: no key " << key << " in " << file.string());
  return {};
}

Eigen::Matrix4d as_4x4(const Eigen::Matrix3d& R) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = R;
  return M;
}

Eigen::Matrix4d as_4x4(const Eigen::Matrix<double, 3, 4>& Rt) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topRows<3>() = Rt;
  return M;
}

struct ProjectionStats {
  int in_image = 0;            // points with z > 0 that land inside the image (lcec's projection)
  int reference_in_image = 0;  // the same count with the reference projection
  int reference_in_01 = 0;     // reference projection inside [0, w) x [0, h) (the data README's count)
  double max_pixel_difference = 0;
};

// Projects every point of `cloud` with lcec's calibration and with the reference 3x4
// `pixel_from_lidar` (pixel ~ M [x; 1]), counting imaged points and the largest pixel gap.
ProjectionStats project_cloud(const std::vector<lcec::PointXYZI>& cloud, const lcec::CameraLidarCalibration& calibration,
                              const Eigen::Matrix<double, 3, 4>& pixel_from_lidar) {
  ProjectionStats stats;
  for (const lcec::PointXYZI& point : cloud) {
    const Eigen::Vector3d p_lidar(point.x, point.y, point.z);
    const Eigen::Vector3d p_camera = calibration.T_camera_lidar * p_lidar;
    Eigen::Vector2d uv;
    const bool imaged = calibration.camera.project(p_camera, uv) && calibration.camera.in_image(uv);
    if (imaged) ++stats.in_image;

    const Eigen::Vector3d h = pixel_from_lidar * p_lidar.homogeneous();
    if (h.z() > lcec::PinholeCamerad::kMinDepth) {
      const Eigen::Vector2d uv_reference = h.head<2>() / h.z();
      if (calibration.camera.in_image(uv_reference)) ++stats.reference_in_image;
      if (uv_reference.x() >= 0 && uv_reference.y() >= 0 && uv_reference.x() < calibration.camera.width() &&
          uv_reference.y() < calibration.camera.height()) {
        ++stats.reference_in_01;
      }
      if (imaged) stats.max_pixel_difference = std::max(stats.max_pixel_difference, (uv - uv_reference).norm());
    }
  }
  return stats;
}

}  // namespace

// ------------------------------------------------------------------------------------------
// The calibration text parser.

TEST_CASE("CalibText: keys, bare lines, lazily parsed values") {
  const std::string text =
      "calib_time: 09-Jan-2012 13:57:47\r\n"
      "# a comment\n"
      "\n"
      "S_rect_02: 1.242000e+03 3.750000e+02\r\n"
      "  R:  1 0 0   0 1 0 0 0 1  \n"
      "plus: +1.5 -2 3e-3\n"
      "empty:\n"
      "0.5 1.5 2.5\n"
      "3.5";
  const lcec::detail::CalibText calib = lcec::detail::CalibText::parse(text, "test text");
  CHECK(calib.has("calib_time"));
  CHECK(calib.has("R"));
  CHECK_FALSE(calib.has("T"));
  CHECK(calib.keys() == std::vector<std::string>{"R", "S_rect_02", "calib_time", "empty", "plus"});
  CHECK(calib.numbers("S_rect_02", 2) == std::vector<double>{1242.0, 375.0});
  CHECK(calib.matrix<3, 3>("R") == Eigen::Matrix3d::Identity());
  CHECK(calib.numbers("plus") == std::vector<double>{1.5, -2.0, 3e-3});
  CHECK(calib.numbers("empty").empty());
  CHECK(calib.keyless_numbers() == std::vector<double>{0.5, 1.5, 2.5, 3.5});
  const Eigen::Matrix<double, 2, 2> M = calib.keyless_matrix<2, 2>();
  CHECK(M(0, 1) == 1.5);
  CHECK(M(1, 0) == 2.5);
  // "09-Jan-2012" is only an error when asked for as a number.
  CHECK_THROWS_WITH_AS(calib.numbers("calib_time"), doctest::Contains("'09-Jan-2012' is not a number"), lcec::FormatError);
}

TEST_CASE("CalibText: matrices are row-major") {
  const lcec::detail::CalibText calib = lcec::detail::CalibText::parse("P: 1 2 3 4 5 6 7 8 9 10 11 12\n", "test text");
  const Eigen::Matrix<double, 3, 4> P = calib.matrix<3, 4>("P");
  CHECK(P(0, 3) == 4.0);
  CHECK(P(1, 0) == 5.0);
  CHECK(P(2, 3) == 12.0);
}

TEST_CASE("CalibText: each malformed entry is a FormatError naming the source, key and problem") {
  const lcec::detail::CalibText calib = lcec::detail::CalibText::parse(
      "short: 1 2 3 4 5 6 7 8 9 10 11\n"
      "word: 1 2 abc 4\n"
      "suffix: 1.0abc\n"
      "nan: 1 nan\n"
      "huge: 1e999\n"
      "plusminus: +-1\n"
      "twice: 1\n"
      "twice: 2\n",
      "file 'calib.txt'");
  const std::string short_message = message_of<lcec::FormatError>([&] { calib.matrix<3, 4>("short"); });
  CHECK_MESSAGE(contains(short_message, "file 'calib.txt'"), short_message);
  CHECK_MESSAGE(contains(short_message, "key \"short\" (line 1) has 11 numbers where 12 are expected"), short_message);
  CHECK_THROWS_WITH_AS(calib.numbers("word"), doctest::Contains("key \"word\" (line 2): value 3 'abc' is not a number"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("suffix"), doctest::Contains("'1.0abc' is not a number"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("nan"), doctest::Contains("'nan' is not a finite number"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("huge"), doctest::Contains("'1e999' is out of the double range"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("plusminus"), doctest::Contains("'+-1' is not a number"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("twice"), doctest::Contains("key \"twice\" is given twice (lines 7 and 8)"), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.numbers("P_rect_02"), doctest::Contains("file 'calib.txt': missing key \"P_rect_02\""), lcec::FormatError);
  CHECK_THROWS_WITH_AS(calib.keyless_numbers(), doctest::Contains("no line of bare numbers"), lcec::FormatError);
  const lcec::detail::CalibText bare = lcec::detail::CalibText::parse("1 2 3\n4 x\n", "bare");
  CHECK_THROWS_WITH_AS(bare.keyless_numbers(), doctest::Contains("line 2: value 2 'x' is not a number"), lcec::FormatError);
  const lcec::detail::CalibText eleven = lcec::detail::CalibText::parse("1 2 3 4 5 6 7 8 9 10 11\n", "bare");
  CHECK_THROWS_WITH_AS((eleven.keyless_matrix<3, 4>()), doctest::Contains("has 11 bare numbers where 12 are expected"),
                       lcec::FormatError);
}

TEST_CASE("CalibText: a missing file is an IoError naming the path") {
  const std::string missing = std::string(LCEC_TEST_TMP_DIR) + "/kitti_no_such_calib.txt";
  const std::string message = message_of<lcec::IoError>([&] { lcec::detail::CalibText::read(missing, "KITTI test calibration"); });
  CHECK_MESSAGE(contains(message, missing), message);
  CHECK_MESSAGE(contains(message, "KITTI test calibration"), message);
}

TEST_CASE("frame ids sort by value when they are numbers, then by text") {
  std::vector<std::string> ids = {"b", "10", "011", "9", "a1", "0011", "0000000000"};
  std::sort(ids.begin(), ids.end(), lcec::detail::frame_id_less);
  CHECK(ids == std::vector<std::string>{"0000000000", "9", "10", "0011", "011", "a1", "b"});
}

// ------------------------------------------------------------------------------------------
// KITTI raw.

TEST_CASE("KITTI raw: intrinsics, image size and the camera-2 baseline" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path calib = fs::path(data_path) / "calib";
  const lcec::CameraLidarCalibration cam2 =
      lcec::read_kitti_raw_calibration((calib / "calib_cam_to_cam.txt").string(), (calib / "calib_velo_to_cam.txt").string());
  const lcec::CameraLidarCalibration cam0 =
      lcec::read_kitti_raw_calibration((calib / "calib_cam_to_cam.txt").string(), (calib / "calib_velo_to_cam.txt").string(), 0);

  // Values of P_rect_02 / S_rect_02 in calib_cam_to_cam.txt.
  CHECK(cam2.camera.fx() == doctest::Approx(721.5377).epsilon(1e-12));
  CHECK(cam2.camera.fy() == doctest::Approx(721.5377).epsilon(1e-12));
  CHECK(cam2.camera.cx() == doctest::Approx(609.5593).epsilon(1e-12));
  CHECK(cam2.camera.cy() == doctest::Approx(172.854).epsilon(1e-12));
  CHECK(cam2.camera.width() == 1242);
  CHECK(cam2.camera.height() == 375);
  CHECK_FALSE(cam2.camera.has_distortion());

  // Camera 0 (P_rect_00's 4th column is zero) is the rectified camera-0 frame itself.
  const Eigen::Matrix4d reference_cam0rect_velo =
      as_4x4(reference_matrix<3, 3>(calib / "calib_cam_to_cam.txt", "R_rect_00")) *
      as_4x4(Eigen::Matrix<double, 3, 4>((Eigen::Matrix<double, 3, 4>() << reference_matrix<3, 3>(calib / "calib_velo_to_cam.txt", "R"),
                                          reference_matrix<3, 1>(calib / "calib_velo_to_cam.txt", "T"))
                                             .finished()));
  LCEC_CHECK_NEAR(cam0.T_camera_lidar.matrix(), reference_cam0rect_velo, 1e-5);  // file rotations: 7 digits

  // T_cam2_velo = [I | K^-1 P_rect_02(:, 3)] * T_cam0rect_velo.
  const Eigen::Matrix<double, 3, 4> P2 = reference_matrix<3, 4>(calib / "calib_cam_to_cam.txt", "P_rect_02");
  const Eigen::Vector3d baseline = P2.leftCols<3>().inverse() * P2.col(3);
  const Eigen::Vector3d translation_difference = cam2.T_camera_lidar.translation() - cam0.T_camera_lidar.translation();
  LCEC_CHECK_NEAR(translation_difference, baseline, 1e-12);
  LCEC_CHECK_NEAR(cam2.T_camera_lidar.linear(), cam0.T_camera_lidar.linear(), 1e-15);
  CHECK(translation_difference.x() == doctest::Approx(0.0598).epsilon(0.01));  // ~6 cm cam0 -> cam2
  CHECK(std::abs(translation_difference.y()) < 1e-3);
  CHECK(translation_difference.z() == doctest::Approx(0.002745884).epsilon(1e-6));
  MESSAGE("T_cam2_velo - T_cam0rect_velo translation: " << translation_difference.transpose() << " m");

  // The mistake the baseline rule avoids: cam0's pose with cam2's K is ~4.3 px off at 10 m.
  const Eigen::Vector3d p_cam0(1.0, 0.5, 10.0);
  Eigen::Vector2d uv_right, uv_wrong;
  REQUIRE(cam2.camera.project(p_cam0 + baseline, uv_right));
  REQUIRE(cam2.camera.project(p_cam0, uv_wrong));
  CHECK((uv_right - uv_wrong).norm() == doctest::Approx(4.3).epsilon(0.05));
}

TEST_CASE("KITTI raw: every frame projects at least 15,000 points into the 1242x375 image" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const lcec::FrameSequence sequence = lcec::open_kitti_raw(data_path);
  REQUIRE(sequence.size() == 10);
  CHECK(sequence.name == "kitti_raw_2011_09_26");
  const fs::path calib = fs::path(data_path) / "calib";
  const Eigen::Matrix<double, 3, 4> pixel_from_lidar =
      (reference_matrix<3, 4>(calib / "calib_cam_to_cam.txt", "P_rect_02") *
       as_4x4(reference_matrix<3, 3>(calib / "calib_cam_to_cam.txt", "R_rect_00")) *
       as_4x4(Eigen::Matrix<double, 3, 4>((Eigen::Matrix<double, 3, 4>() << reference_matrix<3, 3>(calib / "calib_velo_to_cam.txt", "R"),
                                           reference_matrix<3, 1>(calib / "calib_velo_to_cam.txt", "T"))
                                              .finished())))
          .eval();
  for (std::size_t i = 0; i < sequence.size(); ++i) {
    CAPTURE(sequence.frame_ids[i]);
    CHECK(sequence.frame_ids[i] == [&] {
      char id[16];
      std::snprintf(id, sizeof(id), "%010d", static_cast<int>(4 * i));  // frames 0, 4, ..., 36
      return std::string(id);
    }());
    CHECK(fs::path(sequence.lidar_files[i]).stem().string() == sequence.frame_ids[i]);
    CHECK(fs::path(sequence.image_files[i]).stem().string() == sequence.frame_ids[i]);
    CHECK(contains(sequence.image_files[i], "image_02"));
    const ProjectionStats stats = project_cloud(lcec::read_velodyne_bin(sequence.lidar_files[i]), sequence.calibration, pixel_from_lidar);
    MESSAGE("KITTI raw frame " << sequence.frame_ids[i] << ": " << stats.in_image << " points in the image (reference recipe "
                               << stats.reference_in_image << ", in [0, w) x [0, h): " << stats.reference_in_01 << ", max gap " << stats.max_pixel_difference << " px)");
    CHECK(stats.in_image >= 15000);
    CHECK(std::abs(stats.in_image - stats.reference_in_image) <= 2);  // points within 0.01 px of the border may differ
    CHECK(stats.max_pixel_difference < 0.01);
  }
}

TEST_CASE("open_kitti_raw: camera index selects image_0N and P_rect_0N" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  // The shared data holds only image_02: camera 3 has no images, so no frames.
  const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti_raw(data_path, 3); });
  CHECK_MESSAGE(contains(message, "image_03"), message);
  CHECK_MESSAGE(contains(message, "no frames"), message);
  CHECK_THROWS_AS(lcec::open_kitti_raw(data_path, 4), lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::open_kitti_raw(data_path, -1), lcec::InvalidArgument);
  const fs::path calib = fs::path(data_path) / "calib";
  const lcec::CameraLidarCalibration cam3 =
      lcec::read_kitti_raw_calibration((calib / "calib_cam_to_cam.txt").string(), (calib / "calib_velo_to_cam.txt").string(), 3);
  const lcec::CameraLidarCalibration cam0 =
      lcec::read_kitti_raw_calibration((calib / "calib_cam_to_cam.txt").string(), (calib / "calib_velo_to_cam.txt").string(), 0);
  // Camera 3 sits 0.47 m to the right (+x) of camera 0, so T_cam3_cam0 translates by -0.47 m
  // (camera 2 sits 6 cm to the left: +0.06 m, checked above).
  const double dx = cam3.T_camera_lidar.translation().x() - cam0.T_camera_lidar.translation().x();
  CHECK(dx == doctest::Approx(-0.4731).epsilon(0.01));
}

// Builds <root>/2011_09_26/{calib files, 2011_09_26_drive_0001_sync/{velodyne_points,image_02}/data}
// with links to two real frames, one scan without image, and stray files.
fs::path make_official_kitti_raw_tree(const std::string& data_path) {
  const fs::path root = fresh_dir("raw_official");
  const fs::path date = root / "2011_09_26";
  const fs::path drive = date / "2011_09_26_drive_0001_sync";
  fs::create_directories(drive / "velodyne_points" / "data");
  fs::create_directories(drive / "image_02" / "data");
  fs::copy_file(fs::path(data_path) / "calib" / "calib_cam_to_cam.txt", date / "calib_cam_to_cam.txt");
  fs::copy_file(fs::path(data_path) / "calib" / "calib_velo_to_cam.txt", date / "calib_velo_to_cam.txt");
  for (const std::string id : {"0000000008", "0000000004"}) {
    fs::create_symlink(fs::path(data_path) / "velodyne_points" / "data" / (id + ".bin"), drive / "velodyne_points" / "data" / (id + ".bin"));
    fs::create_symlink(fs::path(data_path) / "image_02" / "data" / (id + ".png"), drive / "image_02" / "data" / (id + ".png"));
  }
  fs::create_symlink(fs::path(data_path) / "velodyne_points" / "data" / "0000000012.bin",
                     drive / "velodyne_points" / "data" / "0000000012.bin");  // no image: left out
  write_text(drive / "velodyne_points" / "data" / "timestamps.txt", "not a frame\n");
  write_text(drive / "image_02" / "data" / ".hidden.png", "");
  return drive;
}

TEST_CASE("open_kitti_raw: the official layout (calibration in the date folder above *_sync)" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path drive = make_official_kitti_raw_tree(data_path);
  const lcec::FrameSequence reference = lcec::open_kitti_raw(data_path);
  for (const std::string& argument : {drive.string(), drive.string() + "/", drive.string() + "/./"}) {
    CAPTURE(argument);
    const lcec::FrameSequence sequence = lcec::open_kitti_raw(argument);
    CHECK(sequence.name == "2011_09_26_drive_0001_sync");
    REQUIRE(sequence.size() == 2);
    CHECK(sequence.frame_ids == std::vector<std::string>{"0000000004", "0000000008"});
    CHECK(sequence.lidar_files.size() == 2);
    CHECK(sequence.image_files.size() == 2);
    CHECK(fs::path(sequence.lidar_files[1]).filename() == "0000000008.bin");
    CHECK(fs::path(sequence.image_files[0]).filename() == "0000000004.png");
    LCEC_CHECK_NEAR(sequence.calibration.T_camera_lidar.matrix(), reference.calibration.T_camera_lidar.matrix(), 0.0);
    CHECK(sequence.calibration.camera.fx() == reference.calibration.camera.fx());
    CHECK(lcec::read_velodyne_bin(sequence.lidar_files[0]).size() > 100000);  // the links resolve
  }

  // The same folder not named *_sync does not look in its parent.
  const fs::path renamed = drive.parent_path() / "2011_09_26_drive_0001_extract";
  fs::rename(drive, renamed);
  const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti_raw(renamed.string()); });
  CHECK_MESSAGE(contains(message, "calib_cam_to_cam.txt and calib_velo_to_cam.txt not found"), message);
  CHECK_MESSAGE(contains(message, (renamed / "calib").string()), message);
}

TEST_CASE("open_kitti_raw: calibration in DRIVE/calib or in DRIVE itself" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path drive = make_official_kitti_raw_tree(data_path);
  const fs::path date = drive.parent_path();
  const lcec::FrameSequence reference = lcec::open_kitti_raw(data_path);

  SUBCASE("DRIVE/calib wins over the date folder") {
    fs::create_directories(drive / "calib");
    fs::copy_file(date / "calib_cam_to_cam.txt", drive / "calib" / "calib_cam_to_cam.txt");
    fs::copy_file(date / "calib_velo_to_cam.txt", drive / "calib" / "calib_velo_to_cam.txt");
    // Break the date folder's copy: it must not be read.
    write_text(date / "calib_velo_to_cam.txt", "R: 1 0 0 0 1 0 0 0 1\n");
    const lcec::FrameSequence sequence = lcec::open_kitti_raw(drive.string());
    CHECK(sequence.size() == 2);
    LCEC_CHECK_NEAR(sequence.calibration.T_camera_lidar.matrix(), reference.calibration.T_camera_lidar.matrix(), 0.0);
  }
  SUBCASE("DRIVE itself") {
    fs::rename(date / "calib_cam_to_cam.txt", drive / "calib_cam_to_cam.txt");
    fs::rename(date / "calib_velo_to_cam.txt", drive / "calib_velo_to_cam.txt");
    const lcec::FrameSequence sequence = lcec::open_kitti_raw(drive.string());
    CHECK(sequence.size() == 2);
    LCEC_CHECK_NEAR(sequence.calibration.T_camera_lidar.matrix(), reference.calibration.T_camera_lidar.matrix(), 0.0);
  }
}

TEST_CASE("open_kitti_raw: JPEG images and a calibration without S_rect (the size comes from the images)" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path drive = make_official_kitti_raw_tree(data_path);
  const fs::path date = drive.parent_path();
  const lcec::FrameSequence reference = lcec::open_kitti_raw(data_path);
  for (const std::string id : {"0000000008", "0000000004"}) {
    const fs::path png = drive / "image_02" / "data" / (id + ".png");
    const lcec::Image<lcec::Rgb8> image = lcec::read_image_rgb(png.string());
    fs::remove(png);
    const std::string jpg = (drive / "image_02" / "data" / (id + ".jpg")).string();
    REQUIRE(stbi_write_jpg(jpg.c_str(), image.width(), image.height(), 3, image.data(), 90) != 0);
  }
  write_text(date / "calib_cam_to_cam.txt", replace_line(read_text(date / "calib_cam_to_cam.txt"), "S_rect_02", ""));
  const lcec::FrameSequence sequence = lcec::open_kitti_raw(drive.string());
  REQUIRE(sequence.size() == 2);
  CHECK(sequence.image_files[0].substr(sequence.image_files[0].size() - 4) == ".jpg");
  CHECK(sequence.calibration.camera.width() == 1242);
  CHECK(sequence.calibration.camera.height() == 375);
  LCEC_CHECK_NEAR(sequence.calibration.T_camera_lidar.matrix(), reference.calibration.T_camera_lidar.matrix(), 0.0);
  CHECK(lcec::read_image_rgb(sequence.image_files[1]).width() == 1242);
  // Without S_rect and without an image to take the size from, the key is reported missing.
  CHECK_THROWS_WITH_AS(lcec::read_kitti_raw_calibration((date / "calib_cam_to_cam.txt").string(), (date / "calib_velo_to_cam.txt").string()),
                       doctest::Contains("S_rect_02"), lcec::FormatError);
}

TEST_CASE("open_kitti_raw: folders without frames are an IoError naming the folder" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path drive = fresh_dir("raw_empty") / "2011_09_26_drive_0002_sync";
  fs::create_directories(drive / "calib");
  fs::copy_file(fs::path(data_path) / "calib" / "calib_cam_to_cam.txt", drive / "calib" / "calib_cam_to_cam.txt");
  fs::copy_file(fs::path(data_path) / "calib" / "calib_velo_to_cam.txt", drive / "calib" / "calib_velo_to_cam.txt");

  SUBCASE("no frame folders") {
    const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti_raw(drive.string()); });
    CHECK_MESSAGE(contains(message, drive.string()), message);
    CHECK_MESSAGE(contains(message, "no frames"), message);
    CHECK_MESSAGE(contains(message, "velodyne_points/data"), message);
    CHECK_MESSAGE(contains(message, "image_02/data"), message);
  }
  SUBCASE("empty frame folders") {
    fs::create_directories(drive / "velodyne_points" / "data");
    fs::create_directories(drive / "image_02" / "data");
    const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti_raw(drive.string()); });
    CHECK_MESSAGE(contains(message, drive.string()), message);
    CHECK_MESSAGE(contains(message, "no frame id has both a scan"), message);
    CHECK_MESSAGE(contains(message, "(0 .bin files)"), message);
  }
  SUBCASE("scans and images that do not pair") {
    fs::create_directories(drive / "velodyne_points" / "data");
    fs::create_directories(drive / "image_02" / "data");
    write_text(drive / "velodyne_points" / "data" / "0000000001.bin", "");
    write_text(drive / "image_02" / "data" / "0000000002.png", "");
    const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti_raw(drive.string()); });
    CHECK_MESSAGE(contains(message, "(1 .bin files)"), message);
    CHECK_MESSAGE(contains(message, "(1 .png / .jpg files)"), message);
  }
  SUBCASE("not a folder") {
    const std::string missing = (drive / "nowhere").string();
    CHECK_THROWS_WITH_AS(lcec::open_kitti_raw(missing), doctest::Contains((missing + "': not a folder").c_str()), lcec::IoError);
  }
}

TEST_CASE("KITTI raw calibration: bad files name the file and the problem" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const fs::path dir = fresh_dir("raw_bad_calib");
  const fs::path good_cam = fs::path(data_path) / "calib" / "calib_cam_to_cam.txt";
  const fs::path good_velo = fs::path(data_path) / "calib" / "calib_velo_to_cam.txt";
  const std::string cam_text = read_text(good_cam);
  const std::string velo_text = read_text(good_velo);
  const fs::path bad = dir / "calib_bad.txt";

  SUBCASE("missing file") {
    const std::string missing = (dir / "calib_cam_to_cam.txt").string();
    const std::string message = message_of<lcec::IoError>([&] { lcec::read_kitti_raw_calibration(missing, good_velo.string()); });
    CHECK_MESSAGE(contains(message, missing), message);
    CHECK_MESSAGE(contains(message, "cannot open"), message);
  }
  SUBCASE("a malformed value") {
    write_text(bad, replace_line(cam_text, "P_rect_02",
                                 "P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.4857x8e+01 0.000000e+00 7.215377e+02 "
                                 "1.728540e+02 2.163791e-01 0.000000e+00 0.000000e+00 1.000000e+00 2.745884e-03"));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_raw_calibration(bad.string(), good_velo.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "key \"P_rect_02\""), message);
    CHECK_MESSAGE(contains(message, "value 4 '4.4857x8e+01' is not a number"), message);
  }
  SUBCASE("a missing key") {
    write_text(bad, replace_line(cam_text, "P_rect_02", ""));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_raw_calibration(bad.string(), good_velo.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "missing key \"P_rect_02\""), message);
    // The other cameras' keys are still there: camera 0 reads fine.
    CHECK_NOTHROW(lcec::read_kitti_raw_calibration(bad.string(), good_velo.string(), 0));
  }
  SUBCASE("11 numbers where 12 are expected") {
    write_text(bad, replace_line(cam_text, "P_rect_02",
                                 "P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.485728e+01 0.000000e+00 7.215377e+02 "
                                 "1.728540e+02 2.163791e-01 0.000000e+00 0.000000e+00 1.000000e+00"));
    CHECK_THROWS_WITH_AS(lcec::read_kitti_raw_calibration(bad.string(), good_velo.string()),
                         doctest::Contains("key \"P_rect_02\" (line 26) has 11 numbers where 12 are expected"), lcec::FormatError);
  }
  SUBCASE("a rotation that is not one") {
    write_text(bad, replace_line(velo_text, "R", "R: 1 0 0 0 1 0 0 0 -1"));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_raw_calibration(good_cam.string(), bad.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "not a rotation matrix"), message);
  }
  SUBCASE("a huge translation that overflows when composed with R_rect_00") {
    // Both files are valid on their own: a 45 deg R_rect_00 turns (1.7e308, 1.7e308, 0) into
    // (0, 2.4e308 = inf, 0).
    write_text(bad, replace_line(cam_text, "R_rect_00", "R_rect_00: 0.7071067811865476 -0.7071067811865476 0 0.7071067811865476 0.7071067811865476 0 0 0 1"));
    const fs::path bad_velo = dir / "calib_bad_velo.txt";
    write_text(bad_velo, replace_line(velo_text, "T", "T: 1.7e308 1.7e308 0"));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_raw_calibration(bad.string(), bad_velo.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "transform composed from the file's matrices is not finite"), message);
  }
  SUBCASE("a projection whose left block is not K") {
    write_text(bad, replace_line(cam_text, "P_rect_02", "P_rect_02: 700 0 600 0 5 700 170 0 0 0 1 0"));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_raw_calibration(bad.string(), good_velo.string()); });
    CHECK_MESSAGE(contains(message, "P_rect_02: the left 3x3 block is not an intrinsic matrix"), message);
  }
  SUBCASE("an image size that is not a whole number") {
    write_text(bad, replace_line(cam_text, "S_rect_02", "S_rect_02: 1242.5 375"));
    CHECK_THROWS_WITH_AS(lcec::read_kitti_raw_calibration(bad.string(), good_velo.string()),
                         doctest::Contains("S_rect_02 width must be a positive whole number of pixels"), lcec::FormatError);
  }
  SUBCASE("a bad camera index") {
    CHECK_THROWS_WITH_AS(lcec::read_kitti_raw_calibration(good_cam.string(), good_velo.string(), 4),
                         doctest::Contains("camera_index must be 0..3"), lcec::InvalidArgument);
  }
}

// ------------------------------------------------------------------------------------------
// KITTI-360.

TEST_CASE("KITTI-360: every frame projects at least 25,000 points into the 1408x376 image" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti360_2013_05_28");
  const lcec::FrameSequence sequence = lcec::open_kitti360(data_path);
  REQUIRE(sequence.size() == 10);
  CHECK(sequence.frame_ids.front() == "0000003000");
  CHECK(sequence.frame_ids.back() == "0000003045");
  CHECK(sequence.calibration.camera.width() == 1408);
  CHECK(sequence.calibration.camera.height() == 376);
  CHECK(sequence.calibration.camera.fx() == doctest::Approx(552.554261).epsilon(1e-12));
  CHECK(sequence.calibration.camera.cx() == doctest::Approx(682.049453).epsilon(1e-12));
  CHECK(sequence.calibration.camera.cy() == doctest::Approx(238.769549).epsilon(1e-12));

  const fs::path calib = fs::path(data_path) / "calibration";
  const Eigen::Matrix4d T_velo_cam0 = as_4x4(reference_matrix<3, 4>(calib / "calib_cam_to_velo.txt", ""));
  const Eigen::Matrix<double, 3, 4> pixel_from_lidar =
      (reference_matrix<3, 4>(calib / "perspective.txt", "P_rect_00") * as_4x4(reference_matrix<3, 3>(calib / "perspective.txt", "R_rect_00")) *
       T_velo_cam0.inverse())
          .eval();
  // README: the camera sits ~0.8 m ahead of the LiDAR.
  CHECK((sequence.calibration.T_camera_lidar.inverse().translation()).norm() == doctest::Approx(0.83).epsilon(0.05));

  for (std::size_t i = 0; i < sequence.size(); ++i) {
    CAPTURE(sequence.frame_ids[i]);
    const ProjectionStats stats = project_cloud(lcec::read_velodyne_bin(sequence.lidar_files[i]), sequence.calibration, pixel_from_lidar);
    MESSAGE("KITTI-360 frame " << sequence.frame_ids[i] << ": " << stats.in_image << " points in the image (reference recipe "
                               << stats.reference_in_image << ", in [0, w) x [0, h): " << stats.reference_in_01 << ", max gap " << stats.max_pixel_difference << " px)");
    CHECK(stats.in_image >= 25000);
    CHECK(std::abs(stats.in_image - stats.reference_in_image) <= 2);
    CHECK(stats.max_pixel_difference < 0.01);
    // README: frame 3000 puts 27,707 points in the image, counted with u in [0, w), v in [0, h)
    // (lcec's pixel-centre convention, [-0.5, w - 0.5), gives ~30 fewer).
    if (sequence.frame_ids[i] == "0000003000") CHECK(stats.reference_in_01 == 27707);
  }
}

TEST_CASE("open_kitti360: the official KITTI-360 tree, given a drive folder or root + drive name" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti360_2013_05_28");
  const fs::path root = fresh_dir("360_official") / "KITTI-360";
  const std::string drive_name = "2013_05_28_drive_0000_sync";
  const fs::path images = root / "data_2d_raw" / drive_name / "image_00" / "data_rect";
  const fs::path scans = root / "data_3d_raw" / drive_name / "velodyne_points" / "data";
  fs::create_directories(root / "calibration");
  fs::create_directories(images);
  fs::create_directories(scans);
  for (const std::string file : {"perspective.txt", "calib_cam_to_velo.txt"}) {
    fs::copy_file(fs::path(data_path) / "calibration" / file, root / "calibration" / file);
  }
  for (const std::string id : {"0000003005", "0000003000", "0000003010"}) {
    fs::create_symlink(fs::path(data_path) / "velodyne_points" / "data" / (id + ".bin"), scans / (id + ".bin"));
    fs::create_symlink(fs::path(data_path) / "image_00" / "data_rect" / (id + ".png"), images / (id + ".png"));
  }
  const lcec::FrameSequence reference = lcec::open_kitti360(data_path);

  for (const fs::path& argument : {root / "data_2d_raw" / drive_name, root / "data_3d_raw" / drive_name, root / drive_name}) {
    CAPTURE(argument.string());
    const lcec::FrameSequence sequence = lcec::open_kitti360(argument.string());
    CHECK(sequence.name == drive_name);
    REQUIRE(sequence.size() == 3);
    CHECK(sequence.frame_ids == std::vector<std::string>{"0000003000", "0000003005", "0000003010"});
    CHECK(fs::path(sequence.lidar_files[0]).parent_path() == scans);
    CHECK(fs::path(sequence.image_files[2]).parent_path() == images);
    LCEC_CHECK_NEAR(sequence.calibration.T_camera_lidar.matrix(), reference.calibration.T_camera_lidar.matrix(), 0.0);
  }

  // Another drive name finds the calibration but no frames.
  const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti360((root / "2013_05_28_drive_0009_sync").string()); });
  CHECK_MESSAGE(contains(message, "no frames"), message);
  CHECK_MESSAGE(contains(message, (root / "data_2d_raw" / "2013_05_28_drive_0009_sync" / "image_00" / "data_rect").string()), message);
}

TEST_CASE("KITTI-360 calibration: bad files name the file and the problem" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti360_2013_05_28");
  const fs::path dir = fresh_dir("360_bad_calib");
  const fs::path perspective = fs::path(data_path) / "calibration" / "perspective.txt";
  const fs::path cam_to_velo = fs::path(data_path) / "calibration" / "calib_cam_to_velo.txt";
  const fs::path bad = dir / "bad.txt";

  SUBCASE("cam_to_velo with 11 numbers") {
    write_text(bad, "0.04307104361 -0.08829286498 0.995162929 0.8043914418 -0.999004371 0.007784614041 0.04392796942 0.2993489574 "
                    "-0.01162548558 -0.9960641394 -0.08786966659\n");
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti360_calibration(perspective.string(), bad.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "has 11 bare numbers where 12 are expected"), message);
  }
  SUBCASE("perspective.txt without S_rect_00") {
    write_text(bad, replace_line(read_text(perspective), "S_rect_00", ""));
    const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti360_calibration(bad.string(), cam_to_velo.string()); });
    CHECK_MESSAGE(contains(message, bad.string()), message);
    CHECK_MESSAGE(contains(message, "missing key \"S_rect_00\""), message);
  }
  SUBCASE("missing files") {
    const std::string missing = (dir / "perspective.txt").string();
    CHECK_THROWS_WITH_AS(lcec::read_kitti360_calibration(missing, cam_to_velo.string()), doctest::Contains(missing.c_str()), lcec::IoError);
    const fs::path empty_drive = fresh_dir("360_no_calib") / "drive";
    fs::create_directories(empty_drive);
    const std::string message = message_of<lcec::IoError>([&] { lcec::open_kitti360(empty_drive.string()); });
    CHECK_MESSAGE(contains(message, "perspective.txt and calib_cam_to_velo.txt not found"), message);
    CHECK_MESSAGE(contains(message, (empty_drive / "calibration").string()), message);
  }
}

// ------------------------------------------------------------------------------------------
// KITTI object and odometry.

TEST_CASE("KITTI object 000001: ground truth projects the scan into the 1242x375 image" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_object/training");
  const fs::path calib_file = fs::path(data_path) / "calib" / "000001.txt";
  const lcec::CameraLidarCalibration calibration = lcec::read_kitti_object_calibration(calib_file.string(), 1242, 375);
  CHECK(calibration.camera.fx() == doctest::Approx(721.5377).epsilon(1e-12));
  CHECK(calibration.camera.cx() == doctest::Approx(609.5593).epsilon(1e-12));
  CHECK(calibration.camera.width() == 1242);
  CHECK(calibration.camera.height() == 375);

  const Eigen::Matrix<double, 3, 4> pixel_from_lidar =
      (reference_matrix<3, 4>(calib_file, "P2") * as_4x4(reference_matrix<3, 3>(calib_file, "R0_rect")) *
       as_4x4(reference_matrix<3, 4>(calib_file, "Tr_velo_to_cam")))
          .eval();
  const ProjectionStats stats =
      project_cloud(lcec::read_velodyne_bin((fs::path(data_path) / "velodyne" / "000001.bin").string()), calibration, pixel_from_lidar);
  MESSAGE("KITTI object 000001: " << stats.in_image << " points in the image (reference recipe " << stats.reference_in_image
                                  << ", in [0, w) x [0, h): " << stats.reference_in_01 << ", max gap " << stats.max_pixel_difference << " px)");
  // Measured 18,608 (18,630 counting [0, w) x [0, h)). The threshold keeps 3 % of margin and
  // catches a gross error (a wrong key, a transposed matrix, points behind the camera counted);
  // the 0.01 px agreement with the reference recipe below is the precise check.
  CHECK(stats.in_image >= 18000);
  CHECK(std::abs(stats.in_image - stats.reference_in_image) <= 2);
  CHECK(stats.max_pixel_difference < 0.01);

  // Same drive, same numbers as the KITTI raw 2011_09_26 calibration.
  const std::string raw = ::lcec::test::data_dir() + "/kitti_raw_2011_09_26/calib";
  if (::lcec::test::data_available("kitti_raw_2011_09_26")) {
    const lcec::CameraLidarCalibration from_raw =
        lcec::read_kitti_raw_calibration(raw + "/calib_cam_to_cam.txt", raw + "/calib_velo_to_cam.txt");
    LCEC_CHECK_NEAR(calibration.T_camera_lidar.matrix(), from_raw.T_camera_lidar.matrix(), 1e-9);
  }

  CHECK_THROWS_WITH_AS(lcec::read_kitti_object_calibration(calib_file.string(), 0, 375), doctest::Contains("image size must be positive"),
                       lcec::InvalidArgument);
  CHECK_THROWS_AS(lcec::read_kitti_object_calibration(calib_file.string(), 1242, 375, 4), lcec::InvalidArgument);
}

TEST_CASE("KITTI odometry calib.txt equals the object reader on the same numbers" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_object/training");
  const fs::path object_file = fs::path(data_path) / "calib" / "000001.txt";
  // Tr of an odometry calib.txt is Velodyne -> rectified camera 0: R0_rect * Tr_velo_to_cam.
  const Eigen::Matrix4d Tr = as_4x4(reference_matrix<3, 3>(object_file, "R0_rect")) * as_4x4(reference_matrix<3, 4>(object_file, "Tr_velo_to_cam"));
  std::ostringstream text;
  text << std::setprecision(17);
  for (int n = 0; n < 4; ++n) {
    const Eigen::Matrix<double, 3, 4> P = reference_matrix<3, 4>(object_file, "P" + std::to_string(n));
    text << 'P' << n << ':';
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) text << ' ' << P(r, c);
    }
    text << '\n';
  }
  text << "Tr:";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) text << ' ' << Tr(r, c);
  }
  text << '\n';
  const fs::path odometry_file = fresh_dir("odometry") / "calib.txt";
  write_text(odometry_file, text.str());

  for (int camera = 0; camera < 4; ++camera) {
    CAPTURE(camera);
    const lcec::CameraLidarCalibration odometry = lcec::read_kitti_odometry_calibration(odometry_file.string(), 1241, 376, camera);
    const lcec::CameraLidarCalibration object = lcec::read_kitti_object_calibration(object_file.string(), 1241, 376, camera);
    // Not bit-identical: the object reader projects R0_rect and Tr_velo_to_cam onto SO(3) one
    // by one, the odometry reader their product, and the files' 7-digit rotations are ~1e-6
    // off orthonormal: translations differ by ~3e-9 m. 1e-7 m still fails for any real error.
    LCEC_CHECK_NEAR(odometry.T_camera_lidar.matrix(), object.T_camera_lidar.matrix(), 1e-7);
    LCEC_CHECK_NEAR(odometry.camera.K(), object.camera.K(), 1e-12);
    CHECK(odometry.camera.width() == 1241);
    CHECK(odometry.camera.height() == 376);
  }
  // The default camera differs: odometry 0 (left grey), object 2 (left colour).
  const lcec::CameraLidarCalibration odometry_default = lcec::read_kitti_odometry_calibration(odometry_file.string(), 1241, 376);
  const lcec::CameraLidarCalibration odometry_cam0 = lcec::read_kitti_odometry_calibration(odometry_file.string(), 1241, 376, 0);
  LCEC_CHECK_NEAR(odometry_default.T_camera_lidar.matrix(), odometry_cam0.T_camera_lidar.matrix(), 0.0);
  LCEC_CHECK_NEAR(odometry_cam0.T_camera_lidar.matrix(), Tr, 1e-5);

  // Without Tr: a FormatError naming the file and the key.
  const fs::path without_tr = odometry_file.parent_path() / "calib_without_tr.txt";
  write_text(without_tr, replace_line(text.str(), "Tr", ""));
  const std::string message = message_of<lcec::FormatError>([&] { lcec::read_kitti_odometry_calibration(without_tr.string(), 1241, 376); });
  CHECK_MESSAGE(contains(message, without_tr.string()), message);
  CHECK_MESSAGE(contains(message, "missing key \"Tr\""), message);
}
