#pragma once
/// \file
/// Calibration and frame-list readers for the KITTI family: KITTI raw, KITTI-360, and the
/// KITTI object and odometry benchmarks.
///
/// All of them give the ground truth as a `CameraLidarCalibration`: the rectified camera's
/// pinhole intrinsics (no distortion: the images are rectified) and `T_camera_lidar`, which
/// maps Velodyne points (metres; x forward, y left, z up) into the frame of the chosen
/// camera (metres; x right, y down, z forward): p_camera = T_camera_lidar * p_lidar, and
/// pixel = camera.project(p_camera).
///
/// The baseline rule. KITTI gives every rectified camera N a 3x4 projection
/// P_N = K [I | b_N] that acts on points of the *rectified camera 0* frame; the 4th column
/// K b_N carries camera N's offset from camera 0 (about 6 cm for camera 2). Here
///   K = P_N(:, 0:3),   b_N = K^-1 P_N(:, 3),
///   T_camN_velo = [I | b_N] * T_cam0rect_velo,
/// so that K * (T_camN_velo * p) is exactly P_N * T_cam0rect_velo * [p; 1]. Taking P_0's
/// intrinsics with no shift for camera 2 instead is wrong by ~4.5 px at 10 m.
///
/// Errors: a file that is missing or unreadable, or a folder that holds no frames, throws
/// IoError naming the path; a file with a missing key, a wrong number of values, a token that
/// is not a number, a rotation that is not a rotation or a projection that is not
/// K [I | b] throws FormatError naming the file and the key; a bad argument (camera index,
/// image size) throws InvalidArgument.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/io/calibration.hpp"
#include "lcec/io/detail/calib_text.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/image_io.hpp"

namespace lcec {

// CameraLidarCalibration (intrinsics + T_camera_lidar) lives in lcec/io/calibration.hpp,
// shared with the other data-set readers. The KITTI readers give rectified cameras: no
// distortion.

/// Frames of one drive on disk, in frame order.
struct FrameSequence {
  /// Name of the drive (the drive folder's name).
  std::string name;
  /// Ground-truth calibration of the drive's camera and LiDAR.
  CameraLidarCalibration calibration;
  /// Frame ids (file stems such as "0000000004"), sorted in frame order.
  std::vector<std::string> frame_ids;
  /// Paths of the LiDAR scans (.bin) and images (.png), one per frame id, same order.
  std::vector<std::string> lidar_files, image_files;

  /// Number of frames.
  std::size_t size() const noexcept { return frame_ids.size(); }
};

namespace detail {

/// The message of an lcec::Error without its "lcec: " prefix (to re-wrap it).
inline std::string error_detail(const Error& e) {
  const std::string message = e.what();
  const std::string prefix = "lcec: ";
  return message.compare(0, prefix.size(), prefix) == 0 ? message.substr(prefix.size()) : message;
}

/// A rigid transform read from a file: as isometry_from_rt, but a matrix that is not a
/// rotation is the file's fault, so it throws FormatError naming `what`.
inline Isometry3d rigid_from_file(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const std::string& what) {
  try {
    return isometry_from_rt<double>(R, t, what);
  } catch (const InvalidArgument& e) {
    throw FormatError(error_detail(e));
  }
}

/// Throws InvalidArgument when camera_index is outside [0, 3].
inline void check_kitti_camera_index(int camera_index, const std::string& function) {
  if (camera_index < 0 || camera_index > 3) {
    throw InvalidArgument(function + ": camera_index must be 0..3 (image_00..image_03 / P0..P3), got " + std::to_string(camera_index));
  }
}

/// An image extent read from a file ("S_rect_02: 1.242000e+03 3.750000e+02"): a positive
/// whole number of pixels, else FormatError naming `what`.
inline int image_extent_from_file(double value, const std::string& what) {
  if (!(value >= 1.0 && value <= 1.0e6) || std::abs(value - std::round(value)) > 1e-6) {
    throw FormatError(what + " must be a positive whole number of pixels, got " + std::to_string(value));
  }
  return static_cast<int>(std::lround(value));
}

/// The calibration of rectified camera N from its projection P_N (acting on rectified
/// camera-0 points) and T_cam0rect_velo, by the baseline rule in the file comment.
/// `what` names the file and key of P_N in errors.
inline CameraLidarCalibration kitti_calibration_from_projection(const Eigen::Matrix<double, 3, 4>& P, const Isometry3d& T_cam0rect_velo,
                                                                int width, int height, const std::string& what) {
  const Eigen::Matrix3d K = P.leftCols<3>();
  CameraLidarCalibration calibration;
  try {
    calibration.camera = PinholeCamerad::from_matrix(K, width, height);
  } catch (const InvalidArgument& e) {
    throw FormatError(what + ": the left 3x3 block is not an intrinsic matrix (" + error_detail(e) + ")");
  }
  const Eigen::Vector3d b_camN_cam0 = K.partialPivLu().solve(P.col(3));  // camera 0 -> N offset, rectified frame
  const Isometry3d T_camN_cam0rect = rigid_from_file(Eigen::Matrix3d::Identity(), b_camN_cam0, what + " baseline");
  calibration.T_camera_lidar = T_camN_cam0rect * T_cam0rect_velo;
  // Each matrix was finite on its own; a huge translation can still overflow when composed.
  if (!all_finite(calibration.T_camera_lidar.matrix())) {
    throw FormatError(what + ": the camera <- LiDAR transform composed from the file's matrices is not finite (a translation too large?)");
  }
  return calibration;
}

/// `path` made absolute and lexically normal, without a trailing separator, so that
/// filename() is the folder's own name even for "drive/" or ".".
inline std::filesystem::path normalized_folder(const std::string& path) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(std::filesystem::path(path), ec);
  if (ec) p = std::filesystem::path(path);
  p = p.lexically_normal();
  if (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

/// Frame order: all-digit ids first, by value ("9" < "10"; ties by text), then the others
/// by text. (A strict weak ordering, as std::sort needs: mixing the two rules per pair
/// would not be transitive.)
inline bool frame_id_less(const std::string& a, const std::string& b) {
  const auto all_digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  const bool a_number = all_digits(a), b_number = all_digits(b);
  if (a_number != b_number) return a_number;
  if (a_number) {
    const std::size_t a_start = std::min(a.find_first_not_of('0'), a.size());
    const std::size_t b_start = std::min(b.find_first_not_of('0'), b.size());
    const std::size_t a_digits = a.size() - a_start, b_digits = b.size() - b_start;
    if (a_digits != b_digits) return a_digits < b_digits;
    const int order = a.compare(a_start, a_digits, b, b_start, b_digits);
    if (order != 0) return order < 0;
  }
  return a < b;
}

/// Regular files (or links to them) in `folder` whose name ends with `extension`
/// (".bin"), keyed by stem; hidden files are skipped. Throws IoError when the folder cannot
/// be listed.
inline std::map<std::string, std::string> list_files_by_stem(const std::filesystem::path& folder, const std::string& extension) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  std::filesystem::directory_iterator it(folder, ec);
  if (ec) throw IoError("folder '" + folder.string() + "': cannot list it (" + ec.message() + ")");
  for (; it != std::filesystem::directory_iterator(); it.increment(ec)) {
    if (ec) throw IoError("folder '" + folder.string() + "': listing failed (" + ec.message() + ")");
    const std::filesystem::path& path = it->path();
    const std::string file_name = path.filename().string();
    if (file_name.empty() || file_name[0] == '.' || path.extension().string() != extension) continue;
    std::error_code type_ec;
    if (!std::filesystem::is_regular_file(path, type_ec)) continue;  // follows symlinks
    files.emplace(path.stem().string(), path.string());
  }
  if (ec) throw IoError("folder '" + folder.string() + "': listing failed (" + ec.message() + ")");
  return files;
}

/// Pairs the .bin scans of `lidar_folder` with the .png (or .jpg) images of `image_folder` by frame
/// id, in frame order. Frames present in only one folder are left out. Throws IoError
/// (naming `what` and both folders) when a folder is missing or no frame pairs.
inline void pair_frames(const std::filesystem::path& lidar_folder, const std::filesystem::path& image_folder, const std::string& what,
                        FrameSequence& sequence) {
  const bool has_lidar = is_directory(lidar_folder.string());
  const bool has_images = is_directory(image_folder.string());
  if (!has_lidar || !has_images) {
    std::string missing;
    if (!has_lidar) missing += "'" + lidar_folder.string() + "'";
    if (!has_lidar && !has_images) missing += " and ";
    if (!has_images) missing += "'" + image_folder.string() + "'";
    throw IoError(what + ": no frames: " + missing + (has_lidar || has_images ? " does" : " do") + " not exist");
  }
  const std::map<std::string, std::string> scans = list_files_by_stem(lidar_folder, ".bin");
  // PNG (KITTI's own) or JPEG (re-encoded or other rigs' drives in KITTI's layout); a PNG
  // wins where a frame has both.
  std::map<std::string, std::string> images = list_files_by_stem(image_folder, ".png");
  for (const char* extension : {".jpg", ".jpeg", ".JPG", ".JPEG"}) images.merge(list_files_by_stem(image_folder, extension));
  std::vector<std::string> ids;
  for (const auto& scan : scans) {
    if (images.count(scan.first) != 0) ids.push_back(scan.first);
  }
  if (ids.empty()) {
    throw IoError(what + ": no frames: no frame id has both a scan in '" + lidar_folder.string() + "' (" + std::to_string(scans.size()) +
                  " .bin files) and an image in '" + image_folder.string() + "' (" + std::to_string(images.size()) + " .png / .jpg files)");
  }
  std::sort(ids.begin(), ids.end(), frame_id_less);
  sequence.frame_ids = ids;
  sequence.lidar_files.clear();
  sequence.image_files.clear();
  for (const std::string& id : ids) {
    sequence.lidar_files.push_back(scans.at(id));
    sequence.image_files.push_back(images.at(id));
  }
}

/// The image extent of a KITTI calibration: `key` ("S_rect_02: width height") when the file
/// has it, else the size of `image_file` (drives in KITTI's layout from other rigs often omit
/// S_rect). Throws FormatError when neither gives one.
inline std::pair<int, int> kitti_image_size(const CalibText& text, const std::string& key, const std::string& image_file) {
  if (text.has(key) || image_file.empty()) {
    const std::vector<double> size = text.numbers(key, 2);
    return {image_extent_from_file(size[0], text.source() + ": " + key + " width"),
            image_extent_from_file(size[1], text.source() + ": " + key + " height")};
  }
  const ImageInfo info = read_image_info(image_file);
  return {info.width, info.height};
}

/// The first of `candidates` that is a folder; empty when none is.
inline std::filesystem::path first_folder(const std::vector<std::filesystem::path>& candidates) {
  for (const std::filesystem::path& candidate : candidates) {
    if (is_directory(candidate.string())) return candidate;
  }
  return {};
}

/// "'a', 'b' and 'c'" for error messages.
inline std::string quoted_list(const std::vector<std::filesystem::path>& paths) {
  std::string text;
  for (std::size_t i = 0; i < paths.size(); ++i) {
    if (i > 0) text += i + 1 == paths.size() ? " and " : ", ";
    text += "'" + paths[i].string() + "'";
  }
  return text;
}

}  // namespace detail

/// Ground truth of a KITTI raw drive for rectified camera `camera_index` (0, 1: grey;
/// 2: left colour, the usual one; 3: right colour).
///
/// From `calib_cam_to_cam.txt`: P_rect_0N (3x4), R_rect_00 (3x3), S_rect_0N (width height);
/// from `calib_velo_to_cam.txt`: R (3x3, row-major) and T (3), Velodyne -> unrectified
/// camera 0. T_cam0rect_velo = R_rect_00 (as 4x4) * [R | T]; camera N by the baseline rule
/// (file comment). Errors: see the file comment.
/// Without S_rect_0N in the file the image size is that of `size_image` (when given).
inline CameraLidarCalibration read_kitti_raw_calibration(const std::string& cam_to_cam_file, const std::string& velo_to_cam_file,
                                                         int camera_index = 2, const std::string& size_image = "") {
  detail::check_kitti_camera_index(camera_index, "read_kitti_raw_calibration");
  const detail::CalibText cam_to_cam = detail::CalibText::read(cam_to_cam_file, "KITTI raw camera calibration");
  const detail::CalibText velo_to_cam = detail::CalibText::read(velo_to_cam_file, "KITTI raw Velodyne calibration");
  const std::string suffix = "_0" + std::to_string(camera_index);

  const Eigen::Matrix<double, 3, 4> P = cam_to_cam.matrix<3, 4>("P_rect" + suffix);
  const Eigen::Matrix3d R_rect_00 = cam_to_cam.matrix<3, 3>("R_rect_00");
  const auto [width, height] = detail::kitti_image_size(cam_to_cam, "S_rect" + suffix, size_image);

  const Eigen::Matrix3d R = velo_to_cam.matrix<3, 3>("R");
  const Eigen::Vector3d T = velo_to_cam.matrix<3, 1>("T");

  const Isometry3d T_cam0rect_cam0 = detail::rigid_from_file(R_rect_00, Eigen::Vector3d::Zero(), cam_to_cam.source() + ": R_rect_00");
  const Isometry3d T_cam0_velo = detail::rigid_from_file(R, T, velo_to_cam.source() + ": R, T");
  return detail::kitti_calibration_from_projection(P, T_cam0rect_cam0 * T_cam0_velo, width, height,
                                                   cam_to_cam.source() + ": P_rect" + suffix);
}

/// The frames and ground truth of one KITTI raw drive, for camera `camera_index` (0..3).
///
/// Frames: `DRIVE/velodyne_points/data/<id>.bin` paired with `DRIVE/image_0N/data/<id>.png`
/// by id, in frame order; ids found in only one folder are left out. The calibration files
/// `calib_cam_to_cam.txt` and `calib_velo_to_cam.txt` are looked for, in this order, in
///  - `DRIVE/calib/`,
///  - `DRIVE/` itself,
///  - the date folder above a drive folder named `*_sync` (the official layout:
///    `2011_09_26/calib_cam_to_cam.txt` next to `2011_09_26/2011_09_26_drive_0001_sync/`).
/// Throws IoError when DRIVE is not a folder, the calibration is not found (naming where
/// it looked), a frame folder is missing, or no frame pairs; other errors as
/// read_kitti_raw_calibration.
inline FrameSequence open_kitti_raw(const std::string& drive_dir, int camera_index = 2) {
  detail::check_kitti_camera_index(camera_index, "open_kitti_raw");
  const std::filesystem::path drive = detail::normalized_folder(drive_dir);
  const std::string what = "KITTI raw drive '" + drive_dir + "'";
  if (!detail::is_directory(drive.string())) throw IoError(what + ": not a folder");

  std::vector<std::filesystem::path> calib_candidates = {drive / "calib", drive};
  const std::string drive_name = drive.filename().string();
  const std::string sync_suffix = "_sync";
  if (drive_name.size() > sync_suffix.size() &&
      drive_name.compare(drive_name.size() - sync_suffix.size(), sync_suffix.size(), sync_suffix) == 0) {
    calib_candidates.push_back(drive.parent_path());
  }
  std::filesystem::path calib_folder;
  for (const std::filesystem::path& candidate : calib_candidates) {
    if (detail::is_regular_file((candidate / "calib_cam_to_cam.txt").string()) &&
        detail::is_regular_file((candidate / "calib_velo_to_cam.txt").string())) {
      calib_folder = candidate;
      break;
    }
  }
  if (calib_folder.empty()) {
    throw IoError(what + ": calib_cam_to_cam.txt and calib_velo_to_cam.txt not found together in " + detail::quoted_list(calib_candidates));
  }

  FrameSequence sequence;
  sequence.name = drive_name;
  const std::filesystem::path lidar_folder = drive / "velodyne_points" / "data";
  const std::filesystem::path image_folder = drive / ("image_0" + std::to_string(camera_index)) / "data";
  detail::pair_frames(lidar_folder, image_folder, what, sequence);
  sequence.calibration = read_kitti_raw_calibration((calib_folder / "calib_cam_to_cam.txt").string(),
                                                    (calib_folder / "calib_velo_to_cam.txt").string(), camera_index,
                                                    sequence.image_files.front());
  return sequence;
}

/// Ground truth of a KITTI-360 drive for the rectified perspective camera 0 (image_00).
///
/// From `perspective.txt`: P_rect_00 (3x4), R_rect_00 (3x3), S_rect_00 (width height);
/// from `calib_cam_to_velo.txt`: 12 bare numbers, the 3x4 (row-major) unrectified
/// camera 0 -> Velodyne transform. T_cam0rect_velo = R_rect_00 (as 4x4) * inverse(cam_to_velo),
/// then the baseline rule (P_rect_00's 4th column is zero: no shift). Errors: see the file
/// comment.
/// Without S_rect_00 in the file the image size is that of `size_image` (when given).
inline CameraLidarCalibration read_kitti360_calibration(const std::string& perspective_file, const std::string& cam_to_velo_file,
                                                        const std::string& size_image = "") {
  const detail::CalibText perspective = detail::CalibText::read(perspective_file, "KITTI-360 perspective calibration");
  const detail::CalibText cam_to_velo = detail::CalibText::read(cam_to_velo_file, "KITTI-360 camera-to-Velodyne calibration");

  const Eigen::Matrix<double, 3, 4> P = perspective.matrix<3, 4>("P_rect_00");
  const Eigen::Matrix3d R_rect_00 = perspective.matrix<3, 3>("R_rect_00");
  const auto [width, height] = detail::kitti_image_size(perspective, "S_rect_00", size_image);

  const Eigen::Matrix<double, 3, 4> M_velo_cam0 = cam_to_velo.keyless_matrix<3, 4>();
  const Isometry3d T_velo_cam0 = detail::rigid_from_file(M_velo_cam0.leftCols<3>(), M_velo_cam0.col(3), cam_to_velo.source());
  const Isometry3d T_cam0rect_cam0 = detail::rigid_from_file(R_rect_00, Eigen::Vector3d::Zero(), perspective.source() + ": R_rect_00");
  return detail::kitti_calibration_from_projection(P, T_cam0rect_cam0 * T_velo_cam0.inverse(), width, height,
                                                   perspective.source() + ": P_rect_00");
}

/// The frames and ground truth of one KITTI-360 drive (rectified camera 0).
///
/// Accepted layouts, with DIR the argument and NAME its last path component:
///  - one folder per drive (the shared test data): `DIR/calibration/`,
///    `DIR/image_00/data_rect/`, `DIR/velodyne_points/data/`;
///  - the official KITTI-360 tree `ROOT/calibration/`, `ROOT/data_2d_raw/NAME/image_00/data_rect/`,
///    `ROOT/data_3d_raw/NAME/velodyne_points/data/`, given as DIR = `ROOT/data_2d_raw/NAME`,
///    DIR = `ROOT/data_3d_raw/NAME`, or DIR = `ROOT/NAME` (a root plus a drive name; that
///    folder need not exist).
/// Each of the three parts is looked for first in DIR, then under DIR's parent, then under
/// its grandparent, so mixed trees work too. Frames pair `<id>.bin` with `<id>.png` by id, in
/// frame order; ids found in only one folder are left out. Throws IoError naming where it
/// looked when a part is missing or no frame pairs; other errors as read_kitti360_calibration.
inline FrameSequence open_kitti360(const std::string& dir) {
  const std::filesystem::path drive = detail::normalized_folder(dir);
  const std::string what = "KITTI-360 drive '" + dir + "'";
  const std::filesystem::path name = drive.filename();
  const std::filesystem::path parent = drive.parent_path();
  const std::filesystem::path grandparent = parent.parent_path();
  const auto under_roots = [&](const std::filesystem::path& in_drive, const std::filesystem::path& in_root) {
    return std::vector<std::filesystem::path>{drive / in_drive, parent / in_root, grandparent / in_root};
  };

  const std::vector<std::filesystem::path> calib_candidates = under_roots("calibration", "calibration");
  const std::vector<std::filesystem::path> image_candidates =
      under_roots(std::filesystem::path("image_00") / "data_rect", std::filesystem::path("data_2d_raw") / name / "image_00" / "data_rect");
  const std::vector<std::filesystem::path> lidar_candidates = under_roots(
      std::filesystem::path("velodyne_points") / "data", std::filesystem::path("data_3d_raw") / name / "velodyne_points" / "data");

  std::filesystem::path calib_folder;
  for (const std::filesystem::path& candidate : calib_candidates) {
    if (detail::is_regular_file((candidate / "perspective.txt").string()) &&
        detail::is_regular_file((candidate / "calib_cam_to_velo.txt").string())) {
      calib_folder = candidate;
      break;
    }
  }
  if (calib_folder.empty()) {
    throw IoError(what + ": perspective.txt and calib_cam_to_velo.txt not found together in " + detail::quoted_list(calib_candidates));
  }
  const std::filesystem::path image_folder = detail::first_folder(image_candidates);
  if (image_folder.empty()) throw IoError(what + ": no frames: no image folder among " + detail::quoted_list(image_candidates));
  const std::filesystem::path lidar_folder = detail::first_folder(lidar_candidates);
  if (lidar_folder.empty()) throw IoError(what + ": no frames: no scan folder among " + detail::quoted_list(lidar_candidates));

  FrameSequence sequence;
  sequence.name = name.string();
  detail::pair_frames(lidar_folder, image_folder, what, sequence);
  sequence.calibration = read_kitti360_calibration((calib_folder / "perspective.txt").string(),
                                                   (calib_folder / "calib_cam_to_velo.txt").string(), sequence.image_files.front());
  return sequence;
}

/// Ground truth of a KITTI object-benchmark frame (`training/calib/NNNNNN.txt`) for
/// camera `camera_index` (P0..P3; 2 = image_2, the usual one) and an image of
/// `width x height` pixels (the object benchmark's images vary in size; the file does not
/// say). Keys P0..P3 (3x4), R0_rect (3x3), Tr_velo_to_cam (3x4):
/// T_cam0rect_velo = R0_rect (as 4x4) * Tr_velo_to_cam, then the baseline rule.
/// Throws InvalidArgument for a bad index or size; other errors: see the file comment.
inline CameraLidarCalibration read_kitti_object_calibration(const std::string& calib_file, int width, int height, int camera_index = 2) {
  detail::check_kitti_camera_index(camera_index, "read_kitti_object_calibration");
  if (width <= 0 || height <= 0) {
    throw InvalidArgument("read_kitti_object_calibration: image size must be positive, got " + std::to_string(width) + "x" +
                          std::to_string(height));
  }
  const detail::CalibText calib = detail::CalibText::read(calib_file, "KITTI object calibration");
  const std::string p_key = "P" + std::to_string(camera_index);
  const Eigen::Matrix<double, 3, 4> P = calib.matrix<3, 4>(p_key);
  const Eigen::Matrix3d R0_rect = calib.matrix<3, 3>("R0_rect");
  const Eigen::Matrix<double, 3, 4> Tr = calib.matrix<3, 4>("Tr_velo_to_cam");
  const Isometry3d T_cam0rect_cam0 = detail::rigid_from_file(R0_rect, Eigen::Vector3d::Zero(), calib.source() + ": R0_rect");
  const Isometry3d T_cam0_velo = detail::rigid_from_file(Tr.leftCols<3>(), Tr.col(3), calib.source() + ": Tr_velo_to_cam");
  return detail::kitti_calibration_from_projection(P, T_cam0rect_cam0 * T_cam0_velo, width, height, calib.source() + ": " + p_key);
}

/// Ground truth of a KITTI odometry sequence (`sequences/NN/calib.txt`) for camera
/// `camera_index` (P0..P3; 0 = image_0, the left grey camera) and an image of
/// `width x height` pixels (it varies between sequences; the file does not say). Keys
/// P0..P3 (3x4) and Tr (3x4, Velodyne -> rectified camera 0, R0_rect already applied);
/// camera N by the baseline rule. Throws InvalidArgument for a bad index or size; other
/// errors: see the file comment.
inline CameraLidarCalibration read_kitti_odometry_calibration(const std::string& calib_file, int width, int height, int camera_index = 0) {
  detail::check_kitti_camera_index(camera_index, "read_kitti_odometry_calibration");
  if (width <= 0 || height <= 0) {
    throw InvalidArgument("read_kitti_odometry_calibration: image size must be positive, got " + std::to_string(width) + "x" +
                          std::to_string(height));
  }
  const detail::CalibText calib = detail::CalibText::read(calib_file, "KITTI odometry calibration");
  const std::string p_key = "P" + std::to_string(camera_index);
  const Eigen::Matrix<double, 3, 4> P = calib.matrix<3, 4>(p_key);
  const Eigen::Matrix<double, 3, 4> Tr = calib.matrix<3, 4>("Tr");
  const Isometry3d T_cam0rect_velo = detail::rigid_from_file(Tr.leftCols<3>(), Tr.col(3), calib.source() + ": Tr");
  return detail::kitti_calibration_from_projection(P, T_cam0rect_velo, width, height, calib.source() + ": " + p_key);
}

}  // namespace lcec
