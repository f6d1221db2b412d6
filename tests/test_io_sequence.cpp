// The inputs of `lcec-calibrate --sequence FILE --intrinsics FILE`: camera intrinsics from
// OpenCalib JSON, ROS CameraInfo YAML, OpenCV YAML or plain text, pinhole or fisheye
// (lcec/io/camera_info.hpp), sequence lists in text or JSON and the removal of non-finite
// points (lcec/io/sequence.hpp).
//
// The numbers in the files are written as decimals and read correctly rounded (from_chars),
// so a parsed camera must equal the camera built by hand from the same literals exactly.

#include <doctest/doctest.h>

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/fisheye.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/io/camera_info.hpp"
#include "lcec/io/sequence.hpp"
#include "test_helpers.hpp"

#ifndef LCEC_TEST_TMP_DIR
#define LCEC_TEST_TMP_DIR "/tmp"  // tests/CMakeLists.txt defines it (a folder in the build tree)
#endif

namespace {

using lcec::CameraModel;
using lcec::KannalaBrandtCamerad;
using lcec::PinholeCamerad;
using lcec::PointXYZI;
using lcec::SequenceEntry;
using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::write_text;

std::string tmp_path(const std::string& name) { return std::string(LCEC_TEST_TMP_DIR) + "/io_sequence_" + name; }

/// The test camera: fx 900, fy 901, cx 640.5, cy 360.25, 1280x720, k1..k3 as below.
PinholeCamerad reference_camera(int width = 1280, int height = 720, bool with_k3 = true) {
  lcec::RadTanDistortion<double> d;
  d.k1 = -0.1;
  d.k2 = 0.01;
  d.p1 = 0.001;
  d.p2 = -0.002;
  d.k3 = with_k3 ? 0.0005 : 0.0;
  return PinholeCamerad(900, 901, 640.5, 360.25, width, height, d);
}

/// Exact equality of every parameter (tolerance 0: see the top of this file).
void check_same(const PinholeCamerad& a, const PinholeCamerad& b) {
  CHECK(a.fx() == b.fx());
  CHECK(a.fy() == b.fy());
  CHECK(a.cx() == b.cx());
  CHECK(a.cy() == b.cy());
  CHECK(a.width() == b.width());
  CHECK(a.height() == b.height());
  CHECK(a.distortion().k1 == b.distortion().k1);
  CHECK(a.distortion().k2 == b.distortion().k2);
  CHECK(a.distortion().p1 == b.distortion().p1);
  CHECK(a.distortion().p2 == b.distortion().p2);
  CHECK(a.distortion().k3 == b.distortion().k3);
}

/// A CameraInfo YAML of the reference camera as camera_calibration writes it; the pieces
/// can be replaced to make a bad file.
std::string camera_info_yaml(const std::string& size = "image_width: 1280\nimage_height: 720\n",
                             const std::string& K_data = "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]",
                             const std::string& model = "plumb_bob", const std::string& D_cols = "5",
                             const std::string& D_data = "[-0.1, 0.01, 0.001, -0.002, 0.0005]") {
  return size +
         "camera_name: narrow_stereo\n"
         "camera_matrix:\n"
         "  rows: 3\n"
         "  cols: 3\n"
         "  data: " +
         K_data +
         "\n"
         "distortion_model: " +
         model +
         "\n"
         "distortion_coefficients:\n"
         "  rows: 1\n"
         "  cols: " +
         D_cols +
         "\n"
         "  data: " +
         D_data +
         "\n"
         "rectification_matrix:\n"
         "  rows: 3\n"
         "  cols: 3\n"
         "  data: [1, 0, 0,\n"
         "         0, 1, 0,\n"
         "         0, 0, 1]\n"
         "projection_matrix:\n"
         "  rows: 3\n"
         "  cols: 4\n"
         "  data: [900, 0, 640.5, 0, 0, 901, 360.25, 0, 0, 0, 1, 0]\n";
}

/// The FormatError message of reading `text` as intrinsics (file `name`, size arguments).
std::string intrinsics_error(const std::string& name, const std::string& text, int width = 0, int height = 0) {
  const std::string path = tmp_path(name);
  write_text(path, text);
  return message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(path, width, height); });
}

/// As intrinsics_error, through read_camera_model.
std::string model_error(const std::string& name, const std::string& text, int width = 0, int height = 0) {
  const std::string path = tmp_path(name);
  write_text(path, text);
  return message_of<lcec::FormatError>([&] { (void)lcec::read_camera_model(path, width, height); });
}

/// The test fisheye: the test camera's K and size, k1..k4 as below (those of sim's fisheye rig).
KannalaBrandtCamerad reference_fisheye(double max_incidence_deg = 0) {
  lcec::KannalaBrandtCoefficients<double> k;
  k.k1 = 0.012;
  k.k2 = -0.004;
  k.k3 = 0.0006;
  k.k4 = -0.00005;
  return KannalaBrandtCamerad(900, 901, 640.5, 360.25, 1280, 720, k, max_incidence_deg);
}

/// Exact equality of every parameter of two fisheyes.
void check_same(const KannalaBrandtCamerad& a, const KannalaBrandtCamerad& b) {
  CHECK(a.fx() == b.fx());
  CHECK(a.fy() == b.fy());
  CHECK(a.cx() == b.cx());
  CHECK(a.cy() == b.cy());
  CHECK(a.width() == b.width());
  CHECK(a.height() == b.height());
  CHECK(a.coefficients().k1 == b.coefficients().k1);
  CHECK(a.coefficients().k2 == b.coefficients().k2);
  CHECK(a.coefficients().k3 == b.coefficients().k3);
  CHECK(a.coefficients().k4 == b.coefficients().k4);
  CHECK(a.max_incidence_deg() == b.max_incidence_deg());
  CHECK(a.max_incidence() == b.max_incidence());
}

/// The fisheye of read_camera_model(path, ...); fails the test case for a pinhole.
KannalaBrandtCamerad read_fisheye(const std::string& path, int width = 0, int height = 0, double max_incidence_deg = 0) {
  const CameraModel model = lcec::read_camera_model(path, width, height, max_incidence_deg);
  REQUIRE(model.kind == CameraModel::Kind::fisheye);
  return model.fisheye;
}

/// The pinhole camera of read_camera_model(path, ...); fails the test case for a fisheye.
PinholeCamerad read_pinhole(const std::string& path, int width = 0, int height = 0) {
  const CameraModel model = lcec::read_camera_model(path, width, height);
  REQUIRE(model.kind == CameraModel::Kind::pinhole);
  return model.pinhole;
}

/// The reference camera's k1 k2 p1 p2 k3 and the fisheye's k1..k4 as cv::FileStorage writes
/// them (%.16e: 17 significant digits, which read back to the same doubles).
const char* const kOpenCvRadTan =
    "[ -1.0000000000000001e-01, 1.0000000000000000e-02,\n"
    "       1.0000000000000000e-03, -2.0000000000000000e-03, 5.0000000000000001e-04 ]";
const char* const kOpenCvFisheye = "[ 1.2000000000000000e-02, -4.0000000000000001e-03, 5.9999999999999995e-04, -5.0000000000000002e-05 ]";

/// An OpenCV YAML of the reference camera as OpenCV's camera_calibration tutorial writes it
/// (calibrateCamera's result); the pieces can be replaced. Without `model` lines the
/// camera matrix is on line 8 ("data" 12) and the coefficients on line 14 ("data" 18);
/// `model` goes before them.
struct OpenCvYaml {
  std::string header = "%YAML:1.0\n---\n";
  std::string model;
  std::string K_key = "camera_matrix";
  std::string K_shape = "   rows: 3\n   cols: 3\n";
  std::string K_data = "[ 900., 0., 6.4050000000000000e+02, 0., 901.,\n       3.6025000000000000e+02, 0., 0., 1. ]";
  std::string D_key = "distortion_coefficients";
  std::string D_tag = "!!opencv-matrix";
  std::string D_shape = "   rows: 1\n   cols: 5\n";
  std::string D_data = kOpenCvRadTan;

  std::string text() const {
    return header +
           "calibration_time: \"Tue 14 May 2024 10:21:07 AM CEST\"\n"
           "image_width: 1280\n"
           "image_height: 720\n"
           "# flags:  +fix_k4 +fix_k5\n"
           "flags: 6144\n" +
           model +
           K_key + ": !!opencv-matrix\n" + K_shape + "   dt: d\n   data: " + K_data + "\n" +
           D_key + ": " + D_tag + "\n" + D_shape + "   dt: d\n   data: " + D_data + "\n" +
           "avg_reprojection_error: 2.4012345678901234e-01\n"
           "per_view_reprojection_errors: !!opencv-matrix\n"
           "   rows: 2\n   cols: 1\n   dt: f\n   data: [ 2.31000003e-01, 2.49000005e-01 ]\n"
           "image_points: !!opencv-matrix\n"
           "   rows: 2\n   cols: 2\n   dt: \"2f\"\n   data: [ 1., 2., 3., 4., 5., 6.,\n       7., 8. ]\n";
  }
};

/// The fisheye as the tutorial writes fisheye::calibrate's result: fisheye_model 1, D 4x1.
OpenCvYaml opencv_fisheye_yaml() {
  OpenCvYaml yaml;
  yaml.model = "fisheye_model: 1\n";
  yaml.D_shape = "   rows: 4\n   cols: 1\n";
  yaml.D_data = kOpenCvFisheye;
  return yaml;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Intrinsics: the three formats

TEST_CASE("camera_info: ROS CameraInfo YAML gives the exact K, distortion and size") {
  const std::string path = tmp_path("plumb_bob.yaml");
  write_text(path, camera_info_yaml());
  check_same(lcec::read_camera_intrinsics(path), reference_camera());
  check_same(lcec::read_camera_intrinsics(path, 1280, 720), reference_camera());  // the same size: accepted

  // The layout camera_info_manager writes: K spread over three lines, comments, quoted
  // scalars, a document marker, CRLF line ends; fewer coefficients than the model has
  // are zeros.
  const std::string multiline = tmp_path("multiline.yaml");
  write_text(multiline,
             "%YAML 1.2\r\n---\r\n# written by hand\r\nimage_width: 1280   # pixels\r\nimage_height: 720\r\n"
             "camera_name: \"cam#1\"\r\n"
             "camera_matrix:\r\n  rows: 3\r\n  cols: 3\r\n  data: [ 900.0, 0.0, 640.5,   # row 0\r\n"
             "          0.0, 901.0, 360.25,\r\n\r\n          0.0, 0.0, 1.0 ]\r\n"
             "distortion_model: 'plumb_bob'\r\n"
             "distortion_coefficients:\r\n  rows: 1\r\n  cols: 4\r\n  data: [-0.1, 0.01, 0.001, -0.002]\r\n");
  check_same(lcec::read_camera_intrinsics(multiline), reference_camera(1280, 720, false));

  // rational_polynomial with k4 = k5 = k6 = 0 is the radial-tangential model.
  const std::string rational = tmp_path("rational.yaml");
  write_text(rational, camera_info_yaml("image_width: 1280\nimage_height: 720\n", "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]",
                                        "rational_polynomial", "8", "[-0.1, 0.01, 0.001, -0.002, 0.0005, 0, 0.0, -0]"));
  check_same(lcec::read_camera_intrinsics(rational), reference_camera());

  // No distortion at all: no distortion_coefficients, or camera_info_manager's empty
  // model with empty data (an uncalibrated camera).
  const std::string none = tmp_path("no_distortion.yaml");
  write_text(none, "image_width: 1280\nimage_height: 720\ncamera_matrix:\n  data: [900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]\n");
  const PinholeCamerad undistorted = lcec::read_camera_intrinsics(none);
  CHECK_FALSE(undistorted.has_distortion());
  CHECK(undistorted.fx() == 900.0);
  const std::string empty_model = tmp_path("empty_model.yaml");
  write_text(empty_model, camera_info_yaml("image_width: 1280\nimage_height: 720\n", "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]", "\"\"", "0", "[]"));
  CHECK_FALSE(lcec::read_camera_intrinsics(empty_model).has_distortion());
}

TEST_CASE("camera_info: plain text K with optional distortion coefficients") {
  const std::string k_only = tmp_path("k_only.txt");
  write_text(k_only, "# K of the front camera\n900 0 640.5\n0 901 360.25\n0 0 1\n");
  const PinholeCamerad camera = lcec::read_camera_intrinsics(k_only, 1280, 720);
  CHECK_FALSE(camera.has_distortion());
  CHECK(camera.fx() == 900.0);
  CHECK(camera.fy() == 901.0);
  CHECK(camera.cx() == 640.5);
  CHECK(camera.cy() == 360.25);

  // Commas, one line, '+' signs, exponents, a trailing comment; 5, 4 and 8 coefficients.
  const std::string five = tmp_path("five.txt");
  write_text(five, "9e2, 0, 640.5, 0, +901, 360.25, 0, 0, 1,  -0.1, 1e-2, 0.001, -0.002, 5e-4  # k1 k2 p1 p2 k3\n");
  check_same(lcec::read_camera_intrinsics(five, 1280, 720), reference_camera());

  const std::string four = tmp_path("four.txt");
  write_text(four, "900 0 640.5\n0 901 360.25\n0 0 1\n\n-0.1 0.01 0.001 -0.002\n");
  check_same(lcec::read_camera_intrinsics(four, 1280, 720), reference_camera(1280, 720, false));

  const std::string eight = tmp_path("eight.txt");
  write_text(eight, "900 0 640.5 0 901 360.25 0 0 1\n-0.1 0.01 0.001 -0.002 0.0005 0 0 0\n");
  check_same(lcec::read_camera_intrinsics(eight, 1280, 720), reference_camera());
}

TEST_CASE("camera_info: OpenCalib JSON is delegated, and the three formats give the same camera") {
  const std::string json = tmp_path("opencalib.json");
  write_text(json,
             "  \n{\"front-intrinsic\": {\"param\": {\"img_dist_w\": 1280, \"img_dist_h\": 720,\n"
             "  \"cam_K\": {\"rows\": 3, \"cols\": 3, \"data\": [[900, 0, 640.5], [0, 901, 360.25], [0, 0, 1]]},\n"
             "  \"cam_dist\": {\"rows\": 1, \"cols\": 5, \"data\": [[-0.1, 0.01, 0.001, -0.002, 0.0005]]}}}}\n");
  const std::string yaml = tmp_path("same.yaml");
  write_text(yaml, camera_info_yaml());
  const std::string text = tmp_path("same.txt");
  write_text(text, "900 0 640.5\n0 901 360.25\n0 0 1\n-0.1 0.01 0.001 -0.002 0.0005\n");

  // The format follows the content, not the extension.
  const std::string json_as_txt = tmp_path("opencalib_named.txt");
  std::filesystem::copy_file(json, json_as_txt, std::filesystem::copy_options::overwrite_existing);

  const PinholeCamerad from_json = lcec::read_camera_intrinsics(json);
  check_same(from_json, reference_camera());
  check_same(lcec::read_camera_intrinsics(json_as_txt), from_json);
  check_same(lcec::read_camera_intrinsics(yaml), from_json);
  check_same(lcec::read_camera_intrinsics(text, 1280, 720), from_json);
  // OpenCalib keeps its own rule: the caller's size replaces the stated one.
  check_same(lcec::read_camera_intrinsics(json, 1920, 1080), reference_camera(1920, 1080));
  CHECK(contains(intrinsics_error("bad_opencalib.json", "{\"param\": {\"cam_K\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}}"), "cam_dist"));
}

TEST_CASE("camera_info: read_camera_model gives the fisheye of an equidistant CameraInfo, the pinhole camera of the others") {
  const std::string size = "image_width: 1280\nimage_height: 720\n";
  const std::string K = "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]";
  const std::string equidistant = tmp_path("equidistant.yaml");
  write_text(equidistant, camera_info_yaml(size, K, "equidistant", "4", "[0.012, -0.004, 0.0006, -0.00005]"));
  check_same(read_fisheye(equidistant), reference_fisheye());
  check_same(read_fisheye(equidistant, 1280, 720), reference_fisheye());
  // The incidence limit no file states comes from the caller.
  check_same(read_fisheye(equidistant, 0, 0, 80), reference_fisheye(80));
  CHECK(read_fisheye(equidistant, 0, 0, 80).max_incidence_deg() == 80.0);

  // "fisheye" is a second name; fewer coefficients than four are zeros, none is the pure
  // equidistant projection.
  const std::string alias = tmp_path("fisheye_alias.yaml");
  write_text(alias, camera_info_yaml(size, K, "fisheye", "2", "[0.012, -0.004]"));
  const KannalaBrandtCamerad two = read_fisheye(alias);
  CHECK(two.coefficients().k1 == 0.012);
  CHECK(two.coefficients().k2 == -0.004);
  CHECK(two.coefficients().k3 == 0.0);
  CHECK(two.coefficients().k4 == 0.0);
  const std::string bare = tmp_path("equidistant_bare.yaml");
  write_text(bare, size + "camera_matrix:\n  data: " + K + "\ndistortion_model: equidistant\n");
  const KannalaBrandtCamerad pure = read_fisheye(bare);
  CHECK(pure.coefficients().k1 == 0.0);
  CHECK(pure.coefficients().k4 == 0.0);
  CHECK(pure.fx() == 900.0);

  // The pinhole formats give what read_camera_intrinsics gives.
  const std::string plumb_bob = tmp_path("model_plumb_bob.yaml");
  write_text(plumb_bob, camera_info_yaml());
  check_same(read_pinhole(plumb_bob), reference_camera());
  const std::string rational = tmp_path("model_rational.yaml");
  write_text(rational, camera_info_yaml(size, K, "rational_polynomial", "8", "[-0.1, 0.01, 0.001, -0.002, 0.0005, 0, 0, 0]"));
  check_same(read_pinhole(rational), reference_camera());
  const std::string text = tmp_path("model.txt");
  write_text(text, "900 0 640.5\n0 901 360.25\n0 0 1\n-0.1 0.01 0.001 -0.002 0.0005\n");
  check_same(read_pinhole(text, 1280, 720), reference_camera());
  const std::string json = tmp_path("model_opencalib.json");
  write_text(json,
             "{\"front-intrinsic\": {\"param\": {\"img_dist_w\": 1280, \"img_dist_h\": 720,\n"
             "  \"cam_K\": {\"rows\": 3, \"cols\": 3, \"data\": [[900, 0, 640.5], [0, 901, 360.25], [0, 0, 1]]},\n"
             "  \"cam_dist\": {\"rows\": 1, \"cols\": 5, \"data\": [[-0.1, 0.01, 0.001, -0.002, 0.0005]]}}}}\n");
  check_same(read_pinhole(json), reference_camera());
  // The incidence limit is a fisheye's: a pinhole ignores it.
  const CameraModel pinhole = lcec::read_camera_model(plumb_bob, 0, 0, 80);
  CHECK(pinhole.kind == CameraModel::Kind::pinhole);
  check_same(pinhole.pinhole, reference_camera());
}

TEST_CASE("camera_info: OpenCV YAML, radial-tangential or fisheye, gives the exact numbers") {
  // calibrateCamera's result as the tutorial writes it: !!opencv-matrix, dt, OpenCV's number
  // formats ("900.", "6.4050000000000000e+02"), comments and matrices that are not read.
  const std::string radtan = tmp_path("opencv.yml");
  write_text(radtan, OpenCvYaml().text());
  check_same(read_pinhole(radtan), reference_camera());
  check_same(lcec::read_camera_intrinsics(radtan), reference_camera());
  check_same(lcec::read_camera_intrinsics(radtan, 1280, 720), reference_camera());

  // Column vectors, the other usual key names, the tutorial's "fisheye_model: 0", no
  // directive (the !!opencv-matrix tells the format), rational coefficients that are zero.
  OpenCvYaml other;
  other.header.clear();
  other.model = "fisheye_model: 0\n";
  other.K_key = "cameraMatrix";
  other.D_key = "dist_coeffs";
  other.D_shape = "   rows: 8\n   cols: 1\n";
  other.D_data = "[ -0.1, 0.01, 0.001, -0.002, 0.0005, 0., 0., 0. ]";
  const std::string renamed = tmp_path("opencv_renamed.yml");
  write_text(renamed, other.text());
  check_same(read_pinhole(renamed), reference_camera());
  other.K_key = "K";
  other.D_key = "D";
  other.D_shape = "   rows: 1\n   cols: 4\n";
  other.D_data = "[ -0.1, 0.01, 0.001, -0.002 ]";  // four: radial-tangential as fisheye_model says
  write_text(renamed, other.text());
  check_same(read_pinhole(renamed), reference_camera(1280, 720, false));
  other.D_key = "distCoeffs";
  other.model = "distortion_model: plumb_bob\n";
  write_text(renamed, other.text());
  check_same(read_pinhole(renamed), reference_camera(1280, 720, false));

  // fisheye::calibrate's result: fisheye_model 1 (the tutorial), or a distortion_model.
  const std::string fisheye = tmp_path("opencv_fisheye.yml");
  write_text(fisheye, opencv_fisheye_yaml().text());
  check_same(read_fisheye(fisheye), reference_fisheye());
  check_same(read_fisheye(fisheye, 1280, 720, 95), reference_fisheye(95));
  for (const char* model : {"distortion_model: equidistant\n", "distortion_model: fisheye\n",
                            "fisheye_model: 1\ndistortion_model: \"equidistant\"   # both, agreeing\n"}) {
    CAPTURE(model);
    OpenCvYaml named = opencv_fisheye_yaml();
    named.model = model;
    named.K_key = "K";
    named.D_key = "D";
    write_text(fisheye, named.text());
    check_same(read_fisheye(fisheye), reference_fisheye());
  }
}

// ---------------------------------------------------------------------------------------
// Intrinsics: image size

TEST_CASE("camera_info: the image size comes from the file or the caller, and they must agree") {
  const std::string path = tmp_path("size.yaml");
  write_text(path, camera_info_yaml());

  // A stated size that differs from the images names both sizes.
  std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(path, 1920, 1080); });
  CHECK(contains(message, path));
  CHECK(contains(message, "line 1"));
  CHECK(contains(message, "1280x720"));
  CHECK(contains(message, "1920x1080"));
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(path, 0, 721); });
  CHECK(contains(message, "line 2"));
  CHECK(contains(message, "1280x720"));
  CHECK(contains(message, "1280x721"));

  // One side given: it must agree, the other comes from the file.
  CHECK(lcec::read_camera_intrinsics(path, 1280, 0).height() == 720);

  // No size in the file: the caller's fills it in, else the size is unknown.
  const std::string sizeless = tmp_path("sizeless.yaml");
  write_text(sizeless, camera_info_yaml(""));
  check_same(lcec::read_camera_intrinsics(sizeless, 1280, 720), reference_camera());
  message = intrinsics_error("sizeless.yaml", camera_info_yaml(""));
  CHECK(contains(message, sizeless));
  CHECK(contains(message, "image size unknown"));
  // 0 is CameraInfo's "not set".
  const std::string zero = tmp_path("zero_size.yaml");
  write_text(zero, camera_info_yaml("image_width: 0\nimage_height: 0\n"));
  check_same(lcec::read_camera_intrinsics(zero, 1280, 720), reference_camera());
  CHECK(contains(intrinsics_error("zero_size.yaml", camera_info_yaml("image_width: 0\nimage_height: 0\n")), "image size unknown"));

  // Plain text states no size: both sides are needed.
  const std::string text = tmp_path("size.txt");
  write_text(text, "900 0 640.5 0 901 360.25 0 0 1\n");
  for (const auto& size : {std::pair<int, int>{0, 0}, {1280, 0}, {0, 720}}) {
    message = message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(text, size.first, size.second); });
    CHECK(contains(message, text));
    CHECK(contains(message, "image size unknown"));
  }

  message = message_of<lcec::InvalidArgument>([&] { (void)lcec::read_camera_intrinsics(path, -1, 720); });
  CHECK(contains(message, path));
  CHECK(contains(message, ">= 0"));
}

// ---------------------------------------------------------------------------------------
// Intrinsics: errors

TEST_CASE("camera_info: an unreadable file is an IoError naming it") {
  const std::string missing = tmp_path("does_not_exist.yaml");
  std::string message = message_of<lcec::IoError>([&] { (void)lcec::read_camera_intrinsics(missing); });
  CHECK(contains(message, missing));
  CHECK(contains(message, "cannot open"));
  message = message_of<lcec::IoError>([&] { (void)lcec::read_camera_intrinsics(LCEC_TEST_TMP_DIR); });
  CHECK(contains(message, "is a directory"));
}

TEST_CASE("camera_info: bad YAML content names the file, the line and the problem") {
  const std::string size = "image_width: 1280\nimage_height: 720\n";
  const std::string K = "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]";
  const std::string D = "[-0.1, 0.01, 0.001, -0.002, 0.0005]";
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> parts;  // all must be in the message
  };
  const std::vector<Case> cases = {
      {"model.yaml", camera_info_yaml(size, K, "fov", "1", "[0.9]"),
       {"line 8", "distortion_model \"fov\" is not supported", "expected plumb_bob"}},
      // A fisheye is read_camera_model's (the next test cases).
      {"equidistant.yaml", camera_info_yaml(size, K, "equidistant", "4", "[0.1, 0.01, 0, 0]"),
       {"line 8", "distortion_model equidistant", "describes a fisheye (equidistant", "read_camera_intrinsics reads pinhole cameras only",
        "read it with read_camera_model"}},
      {"rational_k4.yaml",
       camera_info_yaml(size, K, "rational_polynomial", "8", "[-0.1, 0.01, 0.001, -0.002, 0.0005, 0.3, 0, 0]"),
       {"line 12", "k4 = 0.3 is not zero", "PinholeCamera models only k1 k2 p1 p2 k3"}},
      {"rational_k6.yaml",
       camera_info_yaml(size, K, "rational_polynomial", "8", "[-0.1, 0.01, 0.001, -0.002, 0.0005, 0, 0, -1e-3]"),
       {"k6 = -0.001 is not zero"}},
      {"too_many.yaml", camera_info_yaml(size, K, "plumb_bob", "6", "[-0.1, 0.01, 0.001, -0.002, 0.0005, 0]"),
       {"line 12", "plumb_bob has at most 5 coefficients, got 6"}},
      {"no_model.yaml", size + "camera_matrix:\n  data: " + K + "\ndistortion_coefficients:\n  data: " + D + "\n",
       {"line 6", "distortion_coefficients without a distortion_model"}},
      {"k_count.yaml", camera_info_yaml(size, "[900, 0, 640.5, 0, 901, 360.25, 0, 0]"), {"line 7", "rows x cols is 3x3 but data has 8"}},
      {"k_count_no_shape.yaml", size + "camera_matrix:\n  data: [900, 0, 640.5, 0, 901, 360.25, 0, 0]\n", {"line 4", "expected the 9 numbers of K, got 8"}},
      {"skew.yaml", camera_info_yaml(size, "[900, 0.5, 640.5, 0, 901, 360.25, 0, 0, 1]"), {"line 7", "skew K(0,1) must be 0", "0.5"}},
      {"k10.yaml", camera_info_yaml(size, "[900, 0, 640.5, 2, 901, 360.25, 0, 0, 1]"), {"K(1,0) must be 0"}},
      {"last_row.yaml", camera_info_yaml(size, "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 2]"), {"last row of K must be [0 0 1]", "[0 0 2]"}},
      {"last_row_tiny.yaml", camera_info_yaml(size, "[900, 0, 640.5, 0, 901, 360.25, 1e-6, 0, 1]"), {"last row of K", "1e-06"}},
      {"fx.yaml", camera_info_yaml(size, "[-900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]"), {"fx = K(0,0) must be > 0", "-900"}},
      {"fy.yaml", camera_info_yaml(size, "[900, 0, 640.5, 0, 0, 360.25, 0, 0, 1]"), {"fy = K(1,1) must be > 0"}},
      {"nan.yaml", camera_info_yaml(size, "[900, 0, nan, 0, 901, 360.25, 0, 0, 1]"), {"line 7", "element 3 'nan' is not a finite number"}},
      {"word.yaml", camera_info_yaml(size, "[900, 0, cx, 0, 901, 360.25, 0, 0, 1]"), {"element 3 'cx' is not a number"}},
      {"huge.yaml", camera_info_yaml(size, "[1e999, 0, 640.5, 0, 901, 360.25, 0, 0, 1]"), {"'1e999' is out of the double range"}},
      {"hole.yaml", camera_info_yaml(size, "[900, 0, , 0, 901, 360.25, 0, 0, 1]"), {"element 3 is empty"}},
      {"not_list.yaml", camera_info_yaml(size, "900 0 640.5"), {"line 7", "expected a list [a, b, ...], got '900 0 640.5'"}},
      {"unclosed.yaml", size + "camera_matrix:\n  data: [900, 0, 640.5,\n   0, 901, 360.25,\n", {"line 4", "never closed"}},
      {"unbalanced.yaml", size + "camera_matrix:\n  data: [900, 0, 640.5,\n   0, 901]]\n", {"line 5", "unbalanced ']'"}},
      {"nested_list.yaml", size + "camera_matrix:\n  data: [[900, 0, 640.5], [0, 901, 360.25], [0, 0, 1]]\n", {"nested lists"}},
      {"duplicate.yaml", size + "image_width: 640\n" + "camera_matrix:\n  data: " + K + "\n", {"line 3", "\"image_width\" is given twice (lines 1 and 3)"}},
      {"duplicate_child.yaml", size + "camera_matrix:\n  data: " + K + "\n  data: " + K + "\n", {"line 5", "\"camera_matrix.data\" is given twice"}},
      {"no_data.yaml", size + "camera_matrix:\n  rows: 3\n  cols: 3\n", {"line 3", "missing nested key \"data\""}},
      {"flat_matrix.yaml", size + "camera_matrix: " + K + "\n", {"line 3", "expected nested 'rows', 'cols' and 'data' lines"}},
      {"deeper.yaml", size + "camera_matrix:\n  rows: 3\n    cols: 3\n  data: " + K + "\n", {"line 5", "indented alike"}},
      {"block_list.yaml", size + "camera_matrix:\n  data:\n  - 900\n", {"line 5", "expected 'key: value', got '- 900'"}},
      {"tab.yaml", size + "camera_matrix:\n\tdata: " + K + "\n", {"line 4", "tab in the indentation"}},
      {"top_garbage.yaml", size + "camera_matrix:\n  data: " + K + "\njunk\n", {"line 5", "expected 'key: value', got 'junk'"}},
      {"indented_first.yaml", "  camera_matrix:\n    data: " + K + "\n", {"line 1", "indented line before the first top-level key"}},
      {"width_word.yaml", "image_width: wide\nimage_height: 720\ncamera_matrix:\n  data: " + K + "\n", {"line 1", "\"image_width\": 'wide' is not a number"}},
      {"width_fraction.yaml", "image_width: 1280.5\nimage_height: 720\ncamera_matrix:\n  data: " + K + "\n",
       {"line 1", "expected a non-negative integer, got '1280.5'"}},
      {"width_negative.yaml", "image_width: -1280\nimage_height: 720\ncamera_matrix:\n  data: " + K + "\n", {"non-negative integer"}},
      {"model_nested.yaml", size + "camera_matrix:\n  data: " + K + "\ndistortion_model:\n  name: plumb_bob\n", {"line 6", "expected a single value"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string message = intrinsics_error(c.name, c.text);
    CHECK(contains(message, tmp_path(c.name)));
    CHECK(contains(message, "(ROS CameraInfo YAML)"));
    for (const std::string& part : c.parts) {
      CAPTURE(part);
      CHECK(contains(message, part));
    }
  }
}

TEST_CASE("camera_info: read_camera_model names the file, the line and the unknown or bad fisheye model") {
  const std::string size = "image_width: 1280\nimage_height: 720\n";
  const std::string K = "[900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]";
  struct Case {
    std::string name;  // printable by CAPTURE
    std::string text;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"unknown.yaml", camera_info_yaml(size, K, "kannala_brandt", "4", "[0.1, 0.01, 0, 0]"),
       {"line 8", "distortion_model \"kannala_brandt\" is not supported", "equidistant or fisheye"}},
      {"unknown_quoted.yaml", camera_info_yaml(size, K, "'Equidistant'", "4", "[0.1, 0.01, 0, 0]"),
       {"line 8", "\"Equidistant\" is not supported"}},
      {"fisheye_five.yaml", camera_info_yaml(size, K, "equidistant", "5", "[0.1, 0.01, 0, 0, 0]"),
       {"line 12", "distortion_model equidistant has at most 4 coefficients, got 5"}},
      {"fisheye_skew.yaml", camera_info_yaml(size, "[900, 0.5, 640.5, 0, 901, 360.25, 0, 0, 1]", "equidistant", "4", "[0, 0, 0, 0]"),
       {"line 7", "skew K(0,1) must be 0 (KannalaBrandtCamera has no skew)"}},
      {"fisheye_fx.yaml", camera_info_yaml(size, "[0, 0, 640.5, 0, 901, 360.25, 0, 0, 1]", "equidistant", "4", "[0, 0, 0, 0]"),
       {"line 7", "fx = K(0,0) must be > 0"}},
      // theta_d = theta (1 - 0.5 theta^2) stops increasing at 46.8 deg, inside the image.
      {"fisheye_fold.yaml", camera_info_yaml(size, K, "equidistant", "4", "[-0.5, 0, 0, 0]"),
       {"line 12", "theta_d(theta) stops increasing", "max_incidence_deg"}},
      {"fisheye_no_size.yaml", camera_info_yaml("", K, "equidistant", "4", "[0, 0, 0, 0]"), {"image size unknown"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string message = model_error(c.name, c.text);
    CHECK(contains(message, tmp_path(c.name)));
    CHECK(contains(message, "(ROS CameraInfo YAML)"));
    for (const std::string& part : c.parts) {
      CAPTURE(part);
      CHECK(contains(message, part));
    }
  }

  // The incidence limit is the caller's: a bad one is an InvalidArgument naming it.
  const std::string path = tmp_path("unknown.yaml");
  for (const double bad : {-1.0, 180.0, std::numeric_limits<double>::quiet_NaN()}) {
    CAPTURE(bad);
    const std::string message = message_of<lcec::InvalidArgument>([&] { (void)lcec::read_camera_model(path, 0, 0, bad); });
    CHECK(contains(message, "read_camera_model"));
    CHECK(contains(message, path));
    CHECK(contains(message, "max_incidence_deg"));
  }
  const std::string message = message_of<lcec::InvalidArgument>([&] { (void)lcec::read_camera_model(path, 1280, -1); });
  CHECK(contains(message, "read_camera_model '" + path + "': width and height must be >= 0"));
}

TEST_CASE("camera_info: bad OpenCV YAML names the file, the line and the problem") {
  const OpenCvYaml good;
  const auto with = [&good](auto&& change) {
    OpenCvYaml yaml = good;
    change(yaml);
    return yaml.text();
  };
  struct Case {
    std::string name;  // printable by CAPTURE
    std::string text;
    std::vector<std::string> parts;
    bool fisheye_reader_only = false;  // read_camera_intrinsics refuses the file earlier, for being a fisheye
  };
  const std::vector<Case> cases = {
      // Cut off: after the rows of K, inside its data, before the data of the coefficients.
      {"cut_rows.yml", good.text().substr(0, good.text().find("   cols: 3")), {"line 8", "\"camera_matrix\": missing nested key \"data\""}},
      {"cut_data.yml", good.text().substr(0, good.text().find("3.6025")), {"line 12", "the list '[' of \"data\" is never closed"}},
      {"cut_coefficients.yml", good.text().substr(0, good.text().find("   dt: d\n   data: [ -1.0")),
       {"line 14", "\"distortion_coefficients\": missing nested key \"data\""}},
      {"no_cols.yml", with([](OpenCvYaml& y) { y.K_shape = "   rows: 3\n"; }),
       {"line 8", "an !!opencv-matrix needs nested 'rows' and 'cols', \"cols\" is missing"}},
      {"k_count.yml", with([](OpenCvYaml& y) { y.K_data = "[ 900., 0., 640.5, 0., 901., 360.25, 0., 0. ]"; }),
       {"line 12", "\"camera_matrix\": rows x cols is 3x3 but data has 8 numbers"}},
      {"k_shape.yml", with([](OpenCvYaml& y) { y.K_shape = "   rows: 2\n   cols: 3\n"; }), {"line 12", "rows x cols is 2x3 but data has 9"}},
      {"k_nine.yml",
       with([](OpenCvYaml& y) {
         y.K_shape = "   rows: 2\n   cols: 4\n";
         y.K_data = "[ 900., 0., 640.5, 0., 901., 360.25, 0., 0. ]";
       }),
       {"line 12", "\"camera_matrix.data\": expected the 9 numbers of K, got 8"}},
      {"d_count.yml", with([](OpenCvYaml& y) { y.D_data = "[ -0.1, 0.01, 0.001, -0.002 ]"; }),
       {"line 18", "\"distortion_coefficients\": rows x cols is 1x5 but data has 4 numbers"}},
      {"d_six.yml",
       with([](OpenCvYaml& y) {
         y.D_shape = "   rows: 1\n   cols: 6\n";
         y.D_data = "[ -0.1, 0.01, 0.001, -0.002, 0., 0. ]";
       }),
       {"line 18", "6 distortion coefficients, expected 0, 4, 5, 8, 12 or 14"}},
      {"d_ambiguous.yml",
       with([](OpenCvYaml& y) {
         y.D_shape = "   rows: 4\n   cols: 1\n";
         y.D_data = kOpenCvFisheye;
       }),
       {"line 18", "4 distortion coefficients and no distortion_model or fisheye_model", "cv::fisheye's k1 k2 k3 k4"}},
      {"k_word.yml", with([](OpenCvYaml& y) { y.K_data = "[ 900., 0., .NaN, 0., 901., 360.25, 0., 0., 1. ]"; }),
       {"line 12", "element 3 '.NaN' is not a number"}},
      {"two_matrices.yml", with([](OpenCvYaml& y) { y.model = "K: !!opencv-matrix\n   rows: 1\n   cols: 1\n   data: [ 1. ]\n"; }),
       {"line 12", "\"K\" (line 8) and \"camera_matrix\" (line 12) name the same thing"}},
      {"no_matrix.yml", with([](OpenCvYaml& y) { y.K_key = "intrinsics"; }),
       {"missing the camera matrix: no top-level key camera_matrix, cameraMatrix or K"}},
      {"nd_matrix.yml", with([](OpenCvYaml& y) { y.D_tag = "!!opencv-nd-matrix"; }),
       {"line 14", "\"distortion_coefficients\": expected a matrix (an !!opencv-matrix or no tag), got a !!opencv-nd-matrix"}},
      {"tagged_model.yml", with([](OpenCvYaml& y) { y.model = "distortion_model: !!str plumb_bob\n"; }),
       {"line 8", "\"distortion_model\": expected a plain value, got a !!str"}},
      {"unknown_model.yml", with([](OpenCvYaml& y) { y.model = "distortion_model: radtan\n"; }),
       {"line 8", "distortion_model \"radtan\" is not supported"}},
      {"fisheye_flag.yml", with([](OpenCvYaml& y) { y.model = "fisheye_model: 2\n"; }), {"line 8", "\"fisheye_model\": expected 0 or 1, got 2"}},
      {"contradiction.yml", with([](OpenCvYaml& y) { y.model = "distortion_model: plumb_bob\nfisheye_model: 1\n"; }),
       {"line 9", "fisheye_model 1 contradicts distortion_model plumb_bob (line 8)"}},
      {"fisheye_five.yml", with([](OpenCvYaml& y) { y.model = "fisheye_model: 1\n"; }),
       {"line 19", "fisheye_model 1 has at most 4 coefficients, got 5"},
       true},
      {"size.yml", with([](OpenCvYaml& y) { y.header += "image_width: 640\n"; }),
       {"line 5", "\"image_width\" is given twice (lines 3 and 5)"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string path = tmp_path(c.name);
    write_text(path, c.text);
    std::vector<std::string> messages = {message_of<lcec::FormatError>([&] { (void)lcec::read_camera_model(path); })};
    if (!c.fisheye_reader_only) messages.push_back(message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(path); }));
    for (const std::string& message : messages) {
      CHECK(contains(message, path));
      CHECK(contains(message, "(OpenCV YAML)"));
      for (const std::string& part : c.parts) {
        CAPTURE(part);
        CHECK(contains(message, part));
      }
    }
  }

  // read_camera_intrinsics refuses a fisheye, naming the key that makes it one.
  const std::string fisheye = tmp_path("pinhole_reader.yml");
  write_text(fisheye, opencv_fisheye_yaml().text());
  const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_camera_intrinsics(fisheye, 1280, 720); });
  CHECK(contains(message, fisheye));
  CHECK(contains(message, "line 8: fisheye_model 1: the file describes a fisheye (equidistant"));
  CHECK(contains(message, "read it with read_camera_model"));
}

TEST_CASE("camera_info: bad plain-text content names the file, the line and the problem") {
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"short.txt", "900 0 640.5\n0 901 360.25\n", {"has 6 numbers, expected the 9 of K"}},
      {"empty.txt", "# nothing here\n\n", {"has 0 numbers"}},
      {"three_coefficients.txt", "900 0 640.5 0 901 360.25 0 0 1\n\n-0.1 0.01 0.001\n",
       {"line 3", "3 distortion coefficients after K, expected 0, 4, 5, 8, 12 or 14"}},
      {"fifteen.txt", "900 0 640.5 0 901 360.25 0 0 1\n1 2 3 4 5 6 7 8 9 10 11 12 13 14 15\n", {"15 distortion coefficients"}},
      {"k5.txt", "900 0 640.5 0 901 360.25 0 0 1\n-0.1 0.01 0.001 -0.002 0.0005 0 0.2 0\n", {"line 2", "k5 = 0.2 is not zero"}},
      {"thin_prism.txt", "900 0 640.5 0 901 360.25 0 0 1\n0 0 0 0 0 0 0 0 0 0 0.01 0\n", {"s3 = 0.01 is not zero"}},
      {"word.txt", "900 0 640.5\n0 901 cy\n0 0 1\n", {"line 2", "value 6 'cy' is not a number", "ROS CameraInfo YAML"}},
      {"other_yaml.txt", "image_width: 1280\nK: [900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]\n",
       {"line 1", "'image_width:' is not a number", "expected OpenCalib JSON"}},
      {"inf.txt", "900 0 640.5 0 901 inf 0 0 1\n", {"line 1", "'inf' is not a finite number"}},
      {"skew.txt", "900 1 640.5\n0 901 360.25\n0 0 1\n", {"line 1", "skew K(0,1) must be 0"}},
      {"last_row.txt", "# K\n900 0 640.5\n0 901 360.25\n0.1 0 1\n", {"line 2", "last row of K must be [0 0 1]"}},
      {"fx_zero.txt", "0 0 640.5 0 901 360.25 0 0 1\n", {"fx = K(0,0) must be > 0, got 0"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const std::string message = intrinsics_error(c.name, c.text, 1280, 720);
    CHECK(contains(message, tmp_path(c.name)));
    CHECK(contains(message, "(plain text)"));
    for (const std::string& part : c.parts) {
      CAPTURE(part);
      CHECK(contains(message, part));
    }
  }
}

// ---------------------------------------------------------------------------------------
// Sequence lists

namespace {

/// A folder of its own for the list files, so that relative paths resolve into it.
std::string list_folder() {
  const std::string folder = tmp_path("lists");
  std::filesystem::create_directories(folder);
  return folder;
}

void check_entries(const std::vector<SequenceEntry>& entries, const std::vector<SequenceEntry>& expected) {
  REQUIRE(entries.size() == expected.size());
  for (std::size_t i = 0; i < entries.size(); ++i) {
    CAPTURE(i);
    CHECK(entries[i].cloud == expected[i].cloud);
    CHECK(entries[i].image == expected[i].image);
    CHECK(!entries[i].T_world_lidar);
  }
}

/// The pose of the pose tests: a rotation of 30 deg about z, translation (1.5, -2, 0.25).
lcec::Isometry3d test_pose() {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(30.0 * 3.14159265358979323846 / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.5, -2.0, 0.25);
  return T;
}

/// The first `rows` rows of `T`, row-major, separated by `separator`, with 17 significant digits.
std::string pose_numbers(const lcec::Isometry3d& T, int rows, const std::string& separator) {
  std::string out;
  char buffer[40];
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buffer, sizeof buffer, "%.17g", T.matrix()(r, c));
      out += (out.empty() ? "" : separator) + buffer;
    }
  }
  return out;
}

void check_pose(const SequenceEntry& entry, const lcec::Isometry3d& expected) {
  REQUIRE(entry.T_world_lidar.has_value());
  // isometry_from_matrix projects the rotation onto SO(3): exact to rounding.
  CHECK((entry.T_world_lidar->matrix() - expected.matrix()).cwiseAbs().maxCoeff() <= 1e-15);
}

}  // namespace

TEST_CASE("sequence: a text list with comments, blank lines, relative and absolute paths") {
  const std::string folder = list_folder();
  const std::string path = folder + "/frames.txt";
  write_text(path,
             "# cloud            image\n"
             "\n"
             "clouds/0001.pcd    images/0001.png\n"
             "   \t\n"
             "\tclouds/0002.pcd\timages/0002.png   # second frame\r\n"
             "/data/scan#3.pcd /data/image 3.png\n"  // '#' inside a path is no comment; 3 fields
             "");
  std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
  CHECK(contains(message, "sequence list '" + path + "': line 6: expected 2 fields"));
  CHECK(contains(message, "got 3: '/data/scan#3.pcd /data/image 3.png'"));

  write_text(path,
             "\xEF\xBB\xBF# cloud            image\n"
             "\n"
             "clouds/0001.pcd    images/0001.png\n"
             "   \t\n"
             "\tclouds/0002.pcd\timages/0002.png   # second frame\r\n"
             "/data/scan#3.pcd /data/image_3.png\n"
             "../other/4.pcd ./4.png");  // no final line break
  check_entries(lcec::read_sequence_list(path), {{folder + "/clouds/0001.pcd", folder + "/images/0001.png"},
                                                 {folder + "/clouds/0002.pcd", folder + "/images/0002.png"},
                                                 {"/data/scan#3.pcd", "/data/image_3.png"},
                                                 {folder + "/../other/4.pcd", folder + "/./4.png"}});

  // A list given by a bare file name resolves against the working folder: paths stay as listed.
  CHECK(lcec::detail::sequence_path("", "clouds/1.pcd") == "clouds/1.pcd");
  CHECK(lcec::detail::sequence_path("lists", "clouds/1.pcd") == "lists/clouds/1.pcd");
}

TEST_CASE("sequence: bad text lists name the file and the line") {
  const std::string folder = list_folder();
  const std::string path = folder + "/bad.txt";

  write_text(path, "a.pcd a.png\n# one field next\nb.pcd\n");
  std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
  CHECK(contains(message, "sequence list '" + path + "': line 3: expected 2 fields 'cloud image' (paths without spaces), or 14 / 18 with"));
  CHECK(contains(message, "got 1: 'b.pcd'"));

  write_text(path, "a.pcd a.png c.png\n");
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
  CHECK(contains(message, "line 1: expected 2 fields"));
  CHECK(contains(message, "got 3"));

  for (const char* empty : {"", "\n\n", "# only a comment\n  # another\n"}) {
    write_text(path, empty);
    message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
    CHECK(contains(message, "sequence list '" + path + "': no frames"));
  }

  const std::string missing = folder + "/missing.txt";
  message = message_of<lcec::IoError>([&] { (void)lcec::read_sequence_list(missing); });
  CHECK(contains(message, "sequence list '" + missing + "': cannot open"));
}

TEST_CASE("sequence: a text list may give each frame's pose, 3x4 or 4x4 row-major") {
  const std::string folder = list_folder();
  const std::string path = folder + "/posed.txt";
  const lcec::Isometry3d T = test_pose();
  write_text(path, "a.pcd a.png " + pose_numbers(T, 3, " ") + "\n" +  //
                       "b.pcd b.png\t" + pose_numbers(T, 4, "\t") + "  # 4x4\n" +  //
                       "c.pcd c.png\n");
  const std::vector<SequenceEntry> entries = lcec::read_sequence_list(path);
  REQUIRE(entries.size() == 3);
  check_pose(entries[0], T);
  check_pose(entries[1], T);
  CHECK(entries[1].image == folder + "/b.png");
  CHECK(!entries[2].T_world_lidar);

  struct Case {
    std::string line;
    std::string part;
  };
  const std::string rigid = pose_numbers(T, 3, " ");
  const std::vector<Case> cases = {
      {"a.pcd a.png 1 0 0", "line 1: expected 2 fields 'cloud image' (paths without spaces), or 14 / 18 with a 3x4 / 4x4 pose, got 5"},
      {"a.pcd a.png 1 0 x 0 0 1 0 0 0 0 1 0", "line 1: pose value 3 'x' is not a finite number"},
      {"a.pcd a.png 1 0 0 nan 0 1 0 0 0 0 1 0", "line 1: pose value 4 'nan' is not a finite number"},
      {"a.pcd a.png 2 0 0 0 0 2 0 0 0 0 2 0", "line 1: pose: the 3x3 rotation part is not a rotation matrix"},
      {"a.pcd a.png 1 0 0 0 0 -1 0 0 0 0 1 0", "line 1: pose: the 3x3 rotation part is not a rotation matrix"},  // a reflection
      {"a.pcd a.png " + rigid + " 0 0 1 1", "line 1: pose: last row of the 4x4 transform must be 0 0 0 1"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.line);
    write_text(path, c.line + "\n");
    const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
    CHECK(contains(message, "sequence list '" + path + "': " + c.part));
  }
}

TEST_CASE("sequence: a JSON frame's \"pose\", flat or as rows") {
  const std::string folder = list_folder();
  const std::string path = folder + "/posed.json";
  const lcec::Isometry3d T = test_pose();
  const std::string rows = "[[" + pose_numbers(T, 1, ", ") + "], [" +
                           pose_numbers(T, 2, ", ").substr(pose_numbers(T, 1, ", ").size() + 2) + "], [" +
                           pose_numbers(T, 3, ", ").substr(pose_numbers(T, 2, ", ").size() + 2) + "]]";
  write_text(path, "[{\"cloud\": \"a.pcd\", \"image\": \"a.png\", \"pose\": [" + pose_numbers(T, 4, ", ") + "]},\n" +
                       " {\"cloud\": \"b.pcd\", \"image\": \"b.png\", \"pose\": " + rows + "},\n" +
                       " {\"cloud\": \"c.pcd\", \"image\": \"c.png\"}]\n");
  const std::vector<SequenceEntry> entries = lcec::read_sequence_list(path);
  REQUIRE(entries.size() == 3);
  check_pose(entries[0], T);
  check_pose(entries[1], T);
  CHECK(!entries[2].T_world_lidar);

  struct Case {
    std::string pose;
    std::string part;
  };
  const std::vector<Case> cases = {
      {"[1, 0, 0]", "'[0].pose': expected 12 or 16 numbers (row-major) or a 3x4 / 4x4 matrix, got 1x3"},
      {"[[1, 0, 0], [0, 1, 0], [0, 0, 1]]", "'[0].pose': expected 12 or 16 numbers (row-major) or a 3x4 / 4x4 matrix, got 3x3"},
      {"\"identity\"", "'[0].pose': expected an array, got a string"},
      {"[2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0]", "'[0].pose': the 3x3 rotation part is not a rotation matrix"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.pose);
    write_text(path, "[{\"cloud\": \"a.pcd\", \"image\": \"a.png\", \"pose\": " + c.pose + "}]");
    const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
    CHECK(contains(message, path));
    CHECK(contains(message, c.part));
  }
}

TEST_CASE("sequence: JSON lists, bare array or {\"frames\": [...]}") {
  const std::string folder = list_folder();
  const std::string array = folder + "/frames_array.json";
  write_text(array,
             "  [\n  {\"cloud\": \"clouds/0001.pcd\", \"image\": \"images/0001.png\", \"stamp\": 1.5},\n"
             "  {\"image\": \"/abs/0002.png\", \"cloud\": \"/abs/0002.pcd\"}\n]\n");
  check_entries(lcec::read_sequence_list(array),
                {{folder + "/clouds/0001.pcd", folder + "/images/0001.png"}, {"/abs/0002.pcd", "/abs/0002.png"}});

  const std::string object = folder + "/frames_object.json";
  write_text(object, "{\"frames\": [{\"cloud\": \"a b.pcd\", \"image\": \"a b.png\"}]}");  // JSON allows spaces in paths
  check_entries(lcec::read_sequence_list(object), {{folder + "/a b.pcd", folder + "/a b.png"}});
}

TEST_CASE("sequence: bad JSON lists name the file, the line and the JSON path") {
  const std::string folder = list_folder();
  const std::string path = folder + "/bad.json";
  struct Case {
    std::string text;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"[{\"cloud\": \"a.pcd\", \"image\": \"a.png\"},\n {\"cloud\": \"b.pcd\"}]", {":2:2: '[1]': missing key \"image\" (keys present: cloud)"}},
      {"{\"frames\": [\n  {\"image\": \"b.png\"}]}", {":2:3: 'frames[0]': missing key \"cloud\""}},
      {"{\"frames\": []}", {"'frames': no frames"}},
      {"[]", {":1:1: top-level value: no frames"}},
      {"{\"sequence\": []}", {"top-level value: missing key \"frames\""}},
      {"{\"frames\": 3}", {"'frames': expected an array"}},
      {"[\"a.pcd a.png\"]", {"'[0]': expected a frame"}},
      {"[{\"cloud\": 1, \"image\": \"a.png\"}]", {"'[0].cloud': expected a string, got a number"}},
      {"[{\"cloud\": \"\", \"image\": \"a.png\"}]", {"'[0].cloud': empty path"}},
      {"[{\"cloud\": \"a.pcd\", \"image\": \"a.png\"},]", {":1:39: JSON syntax error"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.text);
    write_text(path, c.text);
    const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_sequence_list(path); });
    CHECK(contains(message, path));
    for (const std::string& part : c.parts) {
      CAPTURE(part);
      CHECK(contains(message, part));
    }
  }
}

// ---------------------------------------------------------------------------------------
// Non-finite points

TEST_CASE("sequence: drop_non_finite_points removes NaN and infinite positions, keeps the order") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<PointXYZI> cloud = {
      {1, 2, 3, 10},   {nan, 0, 0, 1},  {4, 5, 6, 20}, {0, inf, 0, 2}, {0, 0, -inf, 3},
      {7, 8, 9, nan},  // a NaN intensity is no position: kept
      {nan, nan, nan, 0}, {-1, -2, -3, 30},
  };
  CHECK(lcec::drop_non_finite_points(cloud) == 4);
  REQUIRE(cloud.size() == 4);
  const float expected_x[] = {1, 4, 7, -1};
  for (std::size_t i = 0; i < cloud.size(); ++i) CHECK(cloud[i].x == expected_x[i]);
  CHECK(cloud[1].intensity == 20.0f);
  CHECK(std::isnan(cloud[2].intensity));

  CHECK(lcec::drop_non_finite_points(cloud) == 0);  // nothing left to remove
  CHECK(cloud.size() == 4);
  std::vector<PointXYZI> empty;
  CHECK(lcec::drop_non_finite_points(empty) == 0);
  std::vector<PointXYZI> all_bad = {{nan, 0, 0, 0}, {0, 0, inf, 0}};
  CHECK(lcec::drop_non_finite_points(all_bad) == 2);
  CHECK(all_bad.empty());
}

TEST_CASE("sequence: drop_missing_returns also removes the organised clouds' 0 0 0, only that") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<PointXYZI> cloud = {
      {1, 2, 3, 10}, {0, 0, 0, 0}, {0, 0, 0.01f, 5},  // on the axis, not the centre: a return
      {nan, 1, 1, 1}, {-0.0f, 0, 0, 7},                // -0 is the centre too
      {0, 4, 0, 9},
  };
  CHECK(lcec::drop_missing_returns(cloud) == 3);
  REQUIRE(cloud.size() == 3);
  CHECK(cloud[0].intensity == 10.0f);
  CHECK(cloud[1].z == 0.01f);
  CHECK(cloud[2].y == 4.0f);
  CHECK(lcec::drop_missing_returns(cloud) == 0);
}
