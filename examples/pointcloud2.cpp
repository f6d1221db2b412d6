// Feeding lcec from a ROS- or PCL-based host without depending on either.
//
//  - PCL: any point struct with members x y z intensity is a point to lcec (core/point_traits.hpp),
//    so `calibrator.add_scene(pcl_cloud.points, image)` works as it is for pcl::PointXYZI.
//  - ROS: a sensor_msgs/PointCloud2 is a byte buffer described by its fields. `to_points` below
//    reads one through a look-alike struct (copy the message's members into it, or template the
//    function on your message type): x y z as FLOAT32 or FLOAT64, intensity as any numeric
//    field type (0 without one), either byte order, organised clouds' NaN points skipped.
//  - Images: lcec::Image<Rgb8> from your buffer, row by row (sensor_msgs/Image "rgb8";
//    for "bgr8" swap the channels).
//
// The program packs a few synthetic scenes into PointCloud2-like messages (organised, with NaN
// returns), converts them back, calibrates, and prints the error against the simulator's truth.
//
//   lcec_pointcloud2 [--scenes N]     (default 10)
#include <lcec/core/metrics.hpp>
#include <lcec/pipeline/calibrator.hpp>
#include <lcec/sim/street.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

/// sensor_msgs/PointField, with its datatype constants.
struct PointField {
  enum : std::uint8_t { INT8 = 1, UINT8 = 2, INT16 = 3, UINT16 = 4, INT32 = 5, UINT32 = 6, FLOAT32 = 7, FLOAT64 = 8 };
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = FLOAT32;
  std::uint32_t count = 1;
};

/// sensor_msgs/PointCloud2's members (the header left out).
struct PointCloud2Like {
  std::uint32_t height = 1, width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};

int field_size(std::uint8_t datatype) {
  switch (datatype) {
    case PointField::INT8: case PointField::UINT8: return 1;
    case PointField::INT16: case PointField::UINT16: return 2;
    case PointField::INT32: case PointField::UINT32: case PointField::FLOAT32: return 4;
    case PointField::FLOAT64: return 8;
    default: return 0;
  }
}

bool host_is_big_endian() {
  const std::uint16_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

/// One field's value at `bytes` as double, bytes swapped when the message's order is not the
/// host's (memcpy: the buffer need not be aligned).
double read_field(const std::uint8_t* bytes, std::uint8_t datatype, bool swap) {
  std::uint8_t raw[8];
  const int n = field_size(datatype);
  for (int i = 0; i < n; ++i) raw[i] = bytes[swap ? n - 1 - i : i];
  switch (datatype) {
    case PointField::INT8: { std::int8_t v; std::memcpy(&v, raw, 1); return v; }
    case PointField::UINT8: return raw[0];
    case PointField::INT16: { std::int16_t v; std::memcpy(&v, raw, 2); return v; }
    case PointField::UINT16: { std::uint16_t v; std::memcpy(&v, raw, 2); return v; }
    case PointField::INT32: { std::int32_t v; std::memcpy(&v, raw, 4); return v; }
    case PointField::UINT32: { std::uint32_t v; std::memcpy(&v, raw, 4); return v; }
    case PointField::FLOAT32: { float v; std::memcpy(&v, raw, 4); return v; }
    default: { double v; std::memcpy(&v, raw, 8); return v; }
  }
}

/// The message as lcec points; throws std::invalid_argument naming what is wrong with it.
std::vector<lcec::PointXYZI> to_points(const PointCloud2Like& msg) {
  const auto find = [&](const char* name) -> const PointField* {
    for (const PointField& f : msg.fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  };
  const PointField* x = find("x");
  const PointField* y = find("y");
  const PointField* z = find("z");
  const PointField* intensity = find("intensity");
  for (const PointField* f : {x, y, z}) {
    if (f == nullptr) throw std::invalid_argument("PointCloud2: no x, y or z field");
    if (f->datatype != PointField::FLOAT32 && f->datatype != PointField::FLOAT64) {
      throw std::invalid_argument("PointCloud2: field '" + f->name + "' is not FLOAT32 or FLOAT64");
    }
  }
  for (const PointField* f : {x, y, z, intensity}) {
    if (f != nullptr && (field_size(f->datatype) == 0 || f->offset + std::uint32_t(field_size(f->datatype)) > msg.point_step)) {
      throw std::invalid_argument("PointCloud2: field '" + f->name + "' has an unknown type or lies past point_step");
    }
  }
  if (msg.row_step < std::uint64_t{msg.width} * msg.point_step || msg.data.size() < std::uint64_t{msg.height} * msg.row_step) {
    throw std::invalid_argument("PointCloud2: data is shorter than height x row_step, or row_step < width x point_step");
  }
  const bool swap = msg.is_bigendian != host_is_big_endian();
  std::vector<lcec::PointXYZI> points;
  points.reserve(std::size_t{msg.width} * msg.height);
  for (std::uint32_t row = 0; row < msg.height; ++row) {
    for (std::uint32_t col = 0; col < msg.width; ++col) {
      const std::uint8_t* p = msg.data.data() + std::size_t{row} * msg.row_step + std::size_t{col} * msg.point_step;
      const auto value = [&](const PointField* f) { return read_field(p + f->offset, f->datatype, swap); };
      const lcec::PointXYZI point{float(value(x)), float(value(y)), float(value(z)), intensity ? float(value(intensity)) : 0.0f};
      if (std::isfinite(point.x) && std::isfinite(point.y) && std::isfinite(point.z)) points.push_back(point);  // NaN: no return
    }
  }
  return points;
}

/// A synthetic scan packed as an organised PointCloud2 (rows of 1000, padded with NaN returns),
/// with x y z intensity as FLOAT32 and a 4-byte gap, as drivers often lay it out.
PointCloud2Like pack(const std::vector<lcec::PointXYZI>& cloud) {
  PointCloud2Like msg;
  msg.fields = {{"x", 0, PointField::FLOAT32, 1}, {"y", 4, PointField::FLOAT32, 1}, {"z", 8, PointField::FLOAT32, 1},
                {"intensity", 16, PointField::FLOAT32, 1}};
  msg.point_step = 20;
  msg.width = 1000;
  msg.height = static_cast<std::uint32_t>(cloud.size() / msg.width + 1);
  msg.row_step = msg.width * msg.point_step;
  msg.data.assign(std::size_t{msg.height} * msg.row_step, 0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < std::size_t{msg.width} * msg.height; ++i) {
    const lcec::PointXYZI p = i < cloud.size() ? cloud[i] : lcec::PointXYZI{nan, nan, nan, 0.0f};
    std::uint8_t* out = msg.data.data() + i * msg.point_step;
    std::memcpy(out, &p.x, 4);
    std::memcpy(out + 4, &p.y, 4);
    std::memcpy(out + 8, &p.z, 4);
    std::memcpy(out + 16, &p.intensity, 4);
  }
  return msg;
}

}  // namespace

int main(int argc, char** argv) {
  int scenes = 10;
  if (argc == 3 && std::string(argv[1]) == "--scenes") scenes = std::atoi(argv[2]);
  if (argc != 1 && !(argc == 3 && scenes >= 1 && scenes <= 20)) {
    std::cerr << "usage: lcec_pointcloud2 [--scenes N]   (N in 1..20)\n";
    return 2;
  }
  lcec::sim::StreetOptions street;
  street.scenes = scenes;
  const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);

  lcec::Calibrator<double> calibrator(sequence.camera);
  for (const lcec::sim::SimScene& scene : sequence.scenes) {
    const PointCloud2Like msg = pack(scene.cloud);
    const std::vector<lcec::PointXYZI> points = to_points(msg);
    if (points.size() != scene.cloud.size()) {
      std::cerr << "conversion lost points: " << points.size() << " of " << scene.cloud.size() << "\n";
      return 1;
    }
    calibrator.add_scene(points, scene.image);
  }
  const lcec::CalibrationResult<double> result = calibrator.solve();
  std::cout << scenes << " scenes through PointCloud2-like messages: " << lcec::to_string(result.status)
            << (result.reason.empty() ? "" : " (" + result.reason + ")") << "\n"
            << lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar) << "\n";
  return result.ok() ? 0 : 3;
}
