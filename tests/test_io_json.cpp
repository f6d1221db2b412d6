// The strict JSON parser (lcec/io/detail/json.hpp) and the JSON-based readers: OpenCalib
// intrinsics/extrinsics and the nuScenes sample's calibration.json (real data).

#include <doctest/doctest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "lcec/io/calibration.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/json.hpp"
#include "lcec/io/nuscenes.hpp"
#include "lcec/io/opencalib.hpp"
#include "test_data.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;
using lcec::test::write_text;

using lcec::detail::JsonDocument;
using lcec::detail::JsonValue;
using lcec::detail::parse_json;

std::string tmp_path(const std::string& name) { return std::string(LCEC_TEST_TMP_DIR) + "/io_json_" + name; }

/// The FormatError message of parsing `text` (source name "doc.json").
std::string syntax_error(const std::string& text, int max_depth = lcec::detail::kJsonMaxDepth) {
  return message_of<lcec::FormatError>([&] { (void)parse_json(text, "doc.json", max_depth); });
}

double number(const std::string& text) { return parse_json(text, "n").root.as_number(); }
std::string string_value(const std::string& text) { return parse_json(text, "s").root.as_string(); }

}  // namespace

// ---------------------------------------------------------------------------------------
// Parser

TEST_CASE("json: numbers, including exponents, negatives, zero and extreme magnitudes") {
  CHECK(number("0") == 0.0);
  CHECK(number("-0") == 0.0);
  CHECK(std::signbit(number("-0")));
  CHECK(number("42") == 42.0);
  CHECK(number("-17") == -17.0);
  CHECK(number("3.25") == 3.25);
  CHECK(number("-0.5") == -0.5);
  CHECK(number("1e3") == 1000.0);
  CHECK(number("1E+3") == 1000.0);
  CHECK(number("2.5e-3") == 0.0025);
  CHECK(number("-1.5E2") == -150.0);
  CHECK(number("0.1") == 0.1);  // correctly rounded, not accumulated digit by digit
  CHECK(number("2117.31") == 2117.31);
  CHECK(number("-0.10814499855041504") == -0.10814499855041504);
  CHECK(number("9007199254740993") == 9007199254740992.0);  // nearest double
  CHECK(number("1.7976931348623157e308") == std::numeric_limits<double>::max());
  CHECK(number("4.9e-324") == std::numeric_limits<double>::denorm_min());
  CHECK(number("1e-400") == 0.0);   // underflow reads as zero
  CHECK(std::signbit(number("-1e-400")));
  CHECK(number(" \t\r\n 7 \n") == 7.0);
  CHECK(contains(syntax_error("1e400"), "doc.json:1:1: JSON syntax error: number out of the range of a double"));
  CHECK(contains(syntax_error("-1e999"), "number out of the range"));
}

TEST_CASE("json: malformed numbers are rejected with their position") {
  CHECK(contains(syntax_error("01"), "doc.json:1:2: JSON syntax error: invalid number, leading zeros are not allowed"));
  CHECK(contains(syntax_error("-"), "doc.json:1:2: JSON syntax error: invalid number, expected a digit"));
  CHECK(contains(syntax_error("1."), "doc.json:1:3: JSON syntax error: invalid number, expected a digit after '.'"));
  CHECK(contains(syntax_error("1e"), "expected a digit in the exponent"));
  CHECK(contains(syntax_error("1e+"), "expected a digit in the exponent"));
  CHECK(contains(syntax_error("+1"), "doc.json:1:1: JSON syntax error: unexpected character '+', expected a value"));
  CHECK(contains(syntax_error(".5"), "unexpected character '.'"));
  CHECK(contains(syntax_error("NaN"), "unexpected character 'N'"));
  CHECK(contains(syntax_error("Infinity"), "unexpected character 'I'"));
  CHECK(contains(syntax_error("0x10"), "doc.json:1:2: JSON syntax error: unexpected character 'x' after the top-level value"));
  CHECK(contains(syntax_error("[1 2]"), "doc.json:1:4: JSON syntax error: unexpected character '2', expected ',' or ']' in an array"));
}

TEST_CASE("json: strings with every escape, \\uXXXX, surrogate pairs and raw UTF-8") {
  CHECK(string_value(R"("plain")") == "plain");
  CHECK(string_value(R"("")").empty());
  CHECK(string_value(R"("q\" b\\ s\/ \b\f\n\r\t")") == "q\" b\\ s/ \b\f\n\r\t");
  CHECK(string_value(R"("\u0041\u00e9\u20AC")") == "A\xC3\xA9\xE2\x82\xAC");      // A, e-acute, euro
  CHECK(string_value(R"("\ud83d\ude00")") == "\xF0\x9F\x98\x80");                  // U+1F600 from a pair
  CHECK(string_value(R"("\u0000")") == std::string(1, '\0'));
  CHECK(string_value("\"caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80\"") == "caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80");
  CHECK(parse_json("\xEF\xBB\xBF\"bom\"", "b").root.as_string() == "bom");  // a leading BOM is skipped

  CHECK(contains(syntax_error(R"("abc)"), "doc.json:1:1: JSON syntax error: unterminated string"));
  CHECK(contains(syntax_error(R"("a\x")"), "doc.json:1:3: JSON syntax error: invalid escape '\\x' in a string"));
  CHECK(contains(syntax_error(R"("\u12G4")"), "invalid \\u escape: character 'G' is not a hex digit"));
  CHECK(contains(syntax_error(R"("\u12")"), "doc.json:1:4: JSON syntax error: truncated \\u escape, expected 4 hex digits"));
  CHECK(contains(syntax_error(R"(["\u12"])"), "invalid \\u escape: character '\"' is not a hex digit"));
  CHECK(contains(syntax_error(R"("\ude00")"), "unpaired low surrogate"));
  CHECK(contains(syntax_error(R"("\ud83d")"), "high surrogate not followed by a \\u low surrogate"));
  CHECK(contains(syntax_error(R"("\ud83d\u0041")"), "high surrogate not followed by a low surrogate"));
  CHECK(contains(syntax_error("\"tab\there\""), "doc.json:1:5: JSON syntax error: raw control character (byte 0x09) in a string"));
  CHECK(contains(syntax_error("\"line\nbreak\""), "raw control character (byte 0x0A)"));
  CHECK(contains(syntax_error("\"\xC3\""), "invalid UTF-8 continuation"));
  CHECK(contains(syntax_error("\"\xFF\""), "invalid UTF-8 lead byte 0xFF"));
  CHECK(contains(syntax_error("\"\xC0\xAF\""), "invalid UTF-8 lead byte 0xC0"));   // overlong '/'
  CHECK(contains(syntax_error("\"\xED\xA0\x80\""), "invalid UTF-8 sequence"));     // an encoded surrogate
  CHECK(contains(syntax_error("\"\xE2\x82\""), "invalid UTF-8 continuation"));
  CHECK(contains(syntax_error("'single'"), "unexpected character '''"));
}

TEST_CASE("json: nesting, literals, member order and access") {
  const JsonDocument doc = parse_json(R"({"b": [1, {"c": [true, false, null]}, "x"], "a": {}, "e": [], "z": -2.5})", "nested.json");
  const JsonValue& root = doc.root;
  REQUIRE(root.is_object());
  REQUIRE(root.as_object().size() == 4);
  CHECK(root.as_object()[0].first == "b");  // file order, not sorted
  CHECK(root.as_object()[1].first == "a");
  const JsonValue& b = *root.find("b");
  REQUIRE(b.as_array().size() == 3);
  CHECK(b.as_array()[0].as_number() == 1.0);
  const JsonValue& c = *b.as_array()[1].find("c");
  CHECK(c.as_array()[0].as_boolean() == true);
  CHECK(c.as_array()[1].as_boolean() == false);
  CHECK(c.as_array()[2].is_null());
  CHECK(b.as_array()[2].as_string() == "x");
  CHECK(root.find("a")->as_object().empty());
  CHECK(root.find("e")->as_array().empty());
  CHECK(root.find("missing") == nullptr);
  CHECK(root.find("z")->as_number() == -2.5);
  CHECK(b.find("anything") == nullptr);  // not an object

  // Positions of values (1-based, bytes).
  const JsonDocument lines = parse_json("{\n  \"k\": [10,\n        20]\n}", "p");
  const JsonValue& second = lines.root.find("k")->as_array()[1];
  CHECK(second.line() == 3);
  CHECK(second.column() == 9);

  // JsonRef: typed access that names file, position and path.
  const lcec::detail::JsonRef ref = doc.ref();
  CHECK(ref.at("b").at(std::size_t{1}).at("c").size() == 3);
  CHECK(ref.at("b").at(std::size_t{1}).at("c").path() == "b[1].c");
  std::string message = message_of<lcec::FormatError>([&] { (void)ref.at("b").at(std::size_t{1}).at("d"); });
  CHECK(contains(message, "nested.json:1:11: 'b[1]': missing key \"d\" (keys present: c)"));
  message = message_of<lcec::FormatError>([&] { (void)ref.at("b").at(std::size_t{2}).number(); });
  CHECK(contains(message, "nested.json:1:39: 'b[2]': expected a number, got a string"));
  message = message_of<lcec::FormatError>([&] { (void)ref.at("b").at(std::size_t{7}); });
  CHECK(contains(message, "'b': expected at least 8 elements, got 3"));
  message = message_of<lcec::FormatError>([&] { (void)ref.at("z").integer(); });
  CHECK(contains(message, "'z': expected an integer, got -2.5"));
  message = message_of<lcec::FormatError>([&] { (void)doc.root.find("b")->as_string(); });
  CHECK(contains(message, "is an array, expected a string"));
}

TEST_CASE("json: matrices and their shapes") {
  const JsonDocument doc = parse_json(R"({"m": [[1, 2, 3], [4, 5, 6]], "row": [7, 8], "ragged": [[1, 2], [3]], "bad": [[1, "x"]]})", "m.json");
  const lcec::detail::JsonRef ref = doc.ref();
  const Eigen::MatrixXd m = ref.at("m").matrix();
  REQUIRE(m.rows() == 2);
  REQUIRE(m.cols() == 3);
  CHECK(m(1, 0) == 4.0);
  CHECK(m(0, 2) == 3.0);
  const Eigen::MatrixXd row = ref.at("row").matrix();
  CHECK(row.rows() == 1);
  CHECK(row(0, 1) == 8.0);
  CHECK(contains(message_of<lcec::FormatError>([&] { (void)ref.at("m").matrix(3, 3); }), "'m': expected a 3x3 matrix, got 2x3"));
  CHECK(contains(message_of<lcec::FormatError>([&] { (void)ref.at("ragged").matrix(); }),
                 "expected a matrix with rows of equal length, row 0 has 2 elements and row 1 has 1"));
  CHECK(contains(message_of<lcec::FormatError>([&] { (void)ref.at("bad").matrix(); }), "'bad[0][1]': expected a number, got a string"));
}

TEST_CASE("json: syntax errors report line:column") {
  CHECK(contains(syntax_error("{\n  \"a\": 1,\n  \"b\" 2\n}"), "doc.json:3:7: JSON syntax error: unexpected character '2', expected ':' after a key"));
  CHECK(contains(syntax_error("[1, 2,]"), "doc.json:1:7: JSON syntax error: unexpected character ']', expected a value"));
  CHECK(contains(syntax_error("{\"a\": 1,}"), "doc.json:1:9: JSON syntax error: unexpected character '}', expected a string key"));
  CHECK(contains(syntax_error("{\"a\": 1 \"b\": 2}"), "doc.json:1:9: JSON syntax error: unexpected character '\"', expected ',' or '}' in an object"));
  CHECK(contains(syntax_error("{a: 1}"), "doc.json:1:2: JSON syntax error: unexpected character 'a', expected a string key"));
  CHECK(contains(syntax_error("{\"a\": 1, \"a\": 2}"), "doc.json:1:10: JSON syntax error: duplicate key \"a\""));
  CHECK(contains(syntax_error("[1, 2"), "doc.json:1:6: JSON syntax error: unexpected end of input, expected ',' or ']' in an array"));
  CHECK(contains(syntax_error(""), "doc.json:1:1: JSON syntax error: unexpected end of input, expected a value"));
  CHECK(contains(syntax_error("  \n\n   "), "doc.json:3:4: JSON syntax error: unexpected end of input, expected a value"));
  CHECK(contains(syntax_error("{} {}"), "doc.json:1:4: JSON syntax error: unexpected character '{' after the top-level value"));
  CHECK(contains(syntax_error("[tru]"), "doc.json:1:2: JSON syntax error: invalid literal, expected 'true'"));
  CHECK(contains(syntax_error("[nul"), "invalid literal, expected 'null'"));
  CHECK(contains(syntax_error("// comment\n1"), "doc.json:1:1: JSON syntax error: unexpected character '/'"));
  CHECK(contains(syntax_error("\r\n\r\n  \x01"), "doc.json:3:3: JSON syntax error: unexpected byte 0x01, expected a value"));
}

TEST_CASE("json: nesting deeper than the limit is rejected, not a stack overflow") {
  const auto nested = [](int depth) { return std::string(static_cast<std::size_t>(depth), '[') + std::string(static_cast<std::size_t>(depth), ']'); };
  CHECK(parse_json(nested(lcec::detail::kJsonMaxDepth), "deep").root.is_array());
  CHECK(contains(syntax_error(nested(lcec::detail::kJsonMaxDepth + 1)),
                 "doc.json:1:257: JSON syntax error: nesting deeper than 256 levels"));
  CHECK(contains(syntax_error(std::string(1000000, '[')), "nesting deeper than 256 levels"));
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"a\":";
  CHECK(contains(syntax_error(objects), "nesting deeper than 256 levels"));
  CHECK(contains(syntax_error(nested(4), 3), "doc.json:1:4: JSON syntax error: nesting deeper than 3 levels"));
  CHECK(parse_json(nested(3), "d", 3).root.is_array());
}

TEST_CASE("json: read_json_file names the missing file") {
  const std::string path = tmp_path("does_not_exist.json");
  const std::string message = message_of<lcec::IoError>([&] { (void)lcec::detail::read_json_file(path); });
  CHECK(contains(message, path));
  CHECK(contains(message, "cannot open"));
  write_text(tmp_path("broken.json"), "{\n  \"x\": [1, 2\n}");
  const std::string broken = message_of<lcec::FormatError>([&] { (void)lcec::detail::read_json_file(tmp_path("broken.json")); });
  CHECK(contains(broken, tmp_path("broken.json") + ":3:1: JSON syntax error"));
}

// ---------------------------------------------------------------------------------------
// OpenCalib files

namespace {

std::string opencalib_intrinsics(const std::string& K_data, const std::string& dist_data, const std::string& size = "\"img_dist_w\": 640, \"img_dist_h\": 480,") {
  return "{\n  \"center_camera-intrinsic\": {\n    \"sensor_name\": \"center_camera\",\n    \"param\": {\n      " + size +
         "\n      \"cam_K\": {\"rows\": 3, \"cols\": 3, \"type\": 6, \"continuous\": true, \"data\": " + K_data +
         "},\n      \"cam_dist\": {\"rows\": 1, \"cols\": 5, \"type\": 6, \"continuous\": true, \"data\": " + dist_data + "}\n    }\n  }\n}\n";
}

const char* kGoodK = "[[500, 0, 320], [0, 510, 240], [0, 0, 1]]";
const char* kGoodDist = "[[-0.1, 0.02, 0.001, -0.002, 0.003]]";

}  // namespace

TEST_CASE("opencalib: intrinsics and extrinsics from small files, size from the file or the caller") {
  const std::string path = tmp_path("intrinsics.json");
  write_text(path, opencalib_intrinsics(kGoodK, kGoodDist));
  const lcec::PinholeCamerad camera = lcec::read_opencalib_intrinsics(path);
  CHECK(camera.fx() == 500.0);
  CHECK(camera.fy() == 510.0);
  CHECK(camera.cx() == 320.0);
  CHECK(camera.cy() == 240.0);
  CHECK(camera.width() == 640);
  CHECK(camera.height() == 480);
  CHECK(camera.distortion().k1 == -0.1);
  CHECK(camera.distortion().k2 == 0.02);
  CHECK(camera.distortion().p1 == 0.001);
  CHECK(camera.distortion().p2 == -0.002);
  CHECK(camera.distortion().k3 == 0.003);
  const lcec::PinholeCamerad resized = lcec::read_opencalib_intrinsics(path, 800, 600);
  CHECK(resized.width() == 800);
  CHECK(resized.height() == 600);

  // A flat row-major "data" list is accepted too.
  const std::string flat = tmp_path("intrinsics_flat.json");
  write_text(flat, opencalib_intrinsics("[500, 0, 320, 0, 510, 240, 0, 0, 1]", "[[-0.1, 0.02, 0.001, -0.002, 0.003]]"));
  CHECK(lcec::read_opencalib_intrinsics(flat).cy() == 240.0);

  const std::string extrinsic = tmp_path("extrinsic.json");
  write_text(extrinsic, R"({"lidar-to-camera-extrinsic": {"param": {"time_lag": 0, "sensor_calib": {"rows": 4, "cols": 4, "data":
      [[0, -1, 0, 0.1], [0, 0, -1, 0.2], [1, 0, 0, 0.3], [0, 0, 0, 1]]}}}})");
  const lcec::Isometry3d T_camera_lidar = lcec::read_opencalib_extrinsics(extrinsic);
  // LiDAR forward (x) becomes camera z; LiDAR left (y) becomes camera -x.
  const Eigen::Vector3d p_camera = T_camera_lidar * Eigen::Vector3d(10, 2, 0);
  CHECK(p_camera.x() == doctest::Approx(-2 + 0.1));
  CHECK(p_camera.y() == doctest::Approx(0.2));
  CHECK(p_camera.z() == doctest::Approx(10 + 0.3));
}

TEST_CASE("opencalib: bad files name the file, the key and the problem") {
  const auto intrinsics_error = [](const std::string& name, const std::string& text) {
    const std::string path = tmp_path(name);
    write_text(path, text);
    const std::string message = message_of<lcec::FormatError>([&] { (void)lcec::read_opencalib_intrinsics(path); });
    CHECK(contains(message, path));
    return message;
  };
  std::string message = intrinsics_error("no_K.json", "{\"cam\": {\"param\": {\"img_dist_w\": 640, \"img_dist_h\": 480, \"cam_dist\": {\"data\": [[0, 0, 0, 0]]}}}}");
  CHECK(contains(message, "'cam.param': missing key \"cam_K\" (keys present: img_dist_w, img_dist_h, cam_dist)"));
  message = intrinsics_error("K_3x2.json", opencalib_intrinsics("[[500, 0], [0, 510], [0, 0]]", kGoodDist));
  CHECK(contains(message, "'center_camera-intrinsic.param.cam_K': \"rows\"/\"cols\" say 3x3 but \"data\" is 3x2"));
  message = intrinsics_error("K_3x2_bare.json", "{\"c\": {\"param\": {\"img_dist_w\": 64, \"img_dist_h\": 48, \"cam_K\": [[5, 0], [0, 5], [0, 0]], \"cam_dist\": [0, 0, 0, 0]}}}");
  CHECK(contains(message, "'c.param.cam_K': expected a 3x3 matrix, got 3x2"));
  message = intrinsics_error("dist_3.json", "{\"c\": {\"param\": {\"img_dist_w\": 64, \"img_dist_h\": 48, \"cam_K\": " + std::string(kGoodK) +
                                                 ", \"cam_dist\": [[0.1, 0.2, 0.3]]}}}");
  CHECK(contains(message, "'c.param.cam_dist': expected 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got a 1x3 matrix"));
  message = intrinsics_error("no_size.json", opencalib_intrinsics(kGoodK, kGoodDist, ""));
  CHECK(contains(message, "missing key \"img_dist_w\""));
  message = intrinsics_error("bad_fx.json", opencalib_intrinsics("[[-500, 0, 320], [0, 510, 240], [0, 0, 1]]", kGoodDist));
  CHECK(contains(message, "'center_camera-intrinsic.param.cam_K': PinholeCamera: fx must be finite and > 0"));
  message = intrinsics_error("K_string.json", opencalib_intrinsics("[[500, 0, 320], [0, \"510\", 240], [0, 0, 1]]", kGoodDist));
  CHECK(contains(message, "'center_camera-intrinsic.param.cam_K.data[1][1]': expected a number, got a string"));
  message = intrinsics_error("no_param.json", "{\"c\": {\"sensor_name\": \"x\"}}");
  CHECK(contains(message, "no \"param\" object"));
  message = intrinsics_error("syntax.json", "{\n  \"c\": {\n    \"param\": {,}\n  }\n}");
  CHECK(contains(message, ":3:15: JSON syntax error"));

  const std::string missing = tmp_path("no_such_intrinsics.json");
  message = message_of<lcec::IoError>([&] { (void)lcec::read_opencalib_intrinsics(missing); });
  CHECK(contains(message, "OpenCalib intrinsics file '" + missing + "': cannot open"));
  message = message_of<lcec::InvalidArgument>([&] { (void)lcec::read_opencalib_intrinsics(missing, -1, 0); });
  CHECK(contains(message, "width and height must be >= 0"));

  const std::string not_rotation = tmp_path("not_rotation.json");
  write_text(not_rotation, R"({"e": {"param": {"sensor_calib": {"rows": 4, "cols": 4, "data": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}}})");
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_opencalib_extrinsics(not_rotation); });
  CHECK(contains(message, not_rotation));
  CHECK(contains(message, "'e.param.sensor_calib': sensor_calib: the 3x3 rotation part is not a rotation matrix"));
  const std::string three_by_four = tmp_path("3x4.json");
  write_text(three_by_four, R"({"e": {"param": {"sensor_calib": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}}})");
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_opencalib_extrinsics(three_by_four); });
  CHECK(contains(message, "expected a 4x4 matrix, got 3x4"));
  const std::string no_calib = tmp_path("no_calib.json");
  write_text(no_calib, R"({"e": {"param": {"time_lag": 0}}})");
  message = message_of<lcec::FormatError>([&] { (void)lcec::read_opencalib_extrinsics(no_calib); });
  CHECK(contains(message, "missing key \"sensor_calib\""));
}

// ---------------------------------------------------------------------------------------
// nuScenes

namespace {

std::string nuscenes_camera_json(const std::string& K, const std::string& extra = "") {
  const std::string T = "[[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]";
  return "{\"image_file\": \"CAM_X/img.jpg\", \"K\": " + K + ", \"distortion\": \"none\", \"T_cam_lidar_static\": " + T +
         ", \"T_cam_lidar_mmdet3d_time_compensated\": " + T + extra + "}";
}

}  // namespace

TEST_CASE("nuscenes: a small calibration.json, paths resolved beside it, camera lookup") {
  const std::string path = tmp_path("nuscenes_small.json");
  write_text(path, "{\"lidar_file\": \"LIDAR_TOP/sweep.pcd.bin\", \"image_size_wh\": [1600, 900], \"cameras\": {\"CAM_A\": " +
                       nuscenes_camera_json("[[1000, 0, 800], [0, 1000, 450], [0, 0, 1]]") + ", \"CAM_B\": " +
                       nuscenes_camera_json("[[900, 0, 320], [0, 900, 240], [0, 0, 1]]", ", \"image_size_wh\": [640, 480]") + "}}");
  const lcec::NuScenesSample sample = lcec::read_nuscenes_sample(path);
  CHECK(sample.lidar_file == std::string(LCEC_TEST_TMP_DIR) + "/LIDAR_TOP/sweep.pcd.bin");
  REQUIRE(sample.cameras.size() == 2);
  CHECK(sample.cameras[0].name == "CAM_A");
  CHECK(sample.cameras[0].image_file == std::string(LCEC_TEST_TMP_DIR) + "/CAM_X/img.jpg");
  CHECK(sample.cameras[0].width == 1600);
  CHECK(sample.cameras[0].calibration.camera.height() == 900);
  CHECK(sample.camera("CAM_B").width == 640);
  CHECK(sample.camera("CAM_B").calibration.camera.fx() == 900.0);
  CHECK_FALSE(sample.camera("CAM_B").calibration.camera.has_distortion());
  const std::string message = message_of<lcec::InvalidArgument>([&] { (void)sample.camera("CAM_C"); });
  CHECK(contains(message, "no camera named 'CAM_C' (cameras: CAM_A, CAM_B)"));

  const auto error_of = [](const std::string& name, const std::string& text) {
    const std::string file = tmp_path(name);
    write_text(file, text);
    const std::string m = message_of<lcec::FormatError>([&] { (void)lcec::read_nuscenes_sample(file); });
    CHECK(contains(m, file));
    return m;
  };
  CHECK(contains(error_of("nu_no_lidar.json", "{\"cameras\": {}}"), "top-level value: missing key \"lidar_file\""));
  CHECK(contains(error_of("nu_no_cameras.json", "{\"lidar_file\": \"a\", \"cameras\": {}}"), "'cameras': no cameras"));
  CHECK(contains(error_of("nu_K.json", "{\"lidar_file\": \"a\", \"image_size_wh\": [10, 10], \"cameras\": {\"C\": " +
                                           nuscenes_camera_json("[[1, 0], [0, 1], [0, 0]]") + "}}"),
                 "'cameras.C.K': expected a 3x3 matrix, got 3x2"));
  CHECK(contains(error_of("nu_size.json", "{\"lidar_file\": \"a\", \"cameras\": {\"C\": " + nuscenes_camera_json("[[1, 0, 0], [0, 1, 0], [0, 0, 1]]") + "}}"),
                 "'cameras.C': no \"image_size_wh\" here nor at the top level"));
  CHECK(contains(error_of("nu_syntax.json", "{\"lidar_file\": \"a\",\n \"cameras\": [}"), ":2:14: JSON syntax error"));
  const std::string missing = tmp_path("no_such_calibration.json");
  CHECK(contains(message_of<lcec::IoError>([&] { (void)lcec::read_nuscenes_sample(missing); }),
                 "nuScenes calibration file '" + missing + "': cannot open"));
}

TEST_CASE("nuscenes: the real sample; ground truth puts the sweep into the six cameras" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("nuscenes_mini_sample");
  const lcec::NuScenesSample sample = lcec::read_nuscenes_sample(data_path + "/calibration.json");
  REQUIRE(sample.cameras.size() == 6);
  CHECK(lcec::detail::is_regular_file(sample.lidar_file));

  // The sweep: float32 x y z intensity ring, 20 bytes a point (read here with a local loop,
  // independent of lcec's readers).
  std::ifstream in(sample.lidar_file, std::ios::binary);
  REQUIRE(in.good());
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(bytes.size() % 20 == 0);
  CHECK(bytes.size() / 20 == 34688);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t offset = 0; offset + 20 <= bytes.size(); offset += 20) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + offset, sizeof xyz);
    points.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  REQUIRE(points.size() == 34688);

  const std::vector<std::string> names = {"CAM_FRONT", "CAM_FRONT_RIGHT", "CAM_FRONT_LEFT", "CAM_BACK", "CAM_BACK_LEFT", "CAM_BACK_RIGHT"};
  int total = 0;
  for (const std::string& name : names) {
    CAPTURE(name);
    const lcec::NuScenesCamera& camera = sample.camera(name);
    CHECK(camera.width == 1600);
    CHECK(camera.height == 900);
    CHECK(camera.calibration.camera.width() == 1600);
    CHECK_FALSE(camera.calibration.camera.has_distortion());
    CHECK(lcec::detail::is_regular_file(camera.image_file));
    const double motion = (camera.calibration.T_camera_lidar.translation() - camera.T_camera_lidar_motion_compensated.translation()).norm();
    CHECK(motion < 0.45);  // the README: up to 0.40 m on this frame
    int in_image = 0, in_image_compensated = 0;
    for (const Eigen::Vector3d& p : points) {
      for (int which = 0; which < 2; ++which) {
        const Eigen::Vector3d p_camera =
            (which == 0 ? camera.calibration.T_camera_lidar : camera.T_camera_lidar_motion_compensated) * p;
        Eigen::Vector2d uv;
        if (p_camera.z() > 0 && camera.calibration.camera.project(p_camera, uv) && camera.calibration.camera.in_image(uv)) {
          (which == 0 ? in_image : in_image_compensated) += 1;
        }
      }
    }
    MESSAGE(name << ": " << in_image << " points with z > 0 inside 1600x900 (static ground truth), " << in_image_compensated
                 << " (motion-compensated); extrinsics differ by " << motion << " m");
    CHECK(in_image > 500);
    total += in_image;
    if (name == "CAM_FRONT") {
      CHECK(in_image >= 2500);  // an independent script measured 2.9k-4.9k
      CHECK(camera.calibration.camera.fx() == doctest::Approx(1266.417203046554));
      CHECK(camera.calibration.T_camera_lidar.translation().z() == doctest::Approx(-0.7590020958692228));
      CHECK(motion > 0.2);
    }
  }
  MESSAGE("all six cameras: " << total << " projections of " << points.size() << " points");
}
