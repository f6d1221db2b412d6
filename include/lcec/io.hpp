#pragma once
/// \file
/// Umbrella header of lcec::io: data-set readers, point-cloud and image files, overlays.
/// Needs the lcec::io target (links Debian's libstb).

#include "lcec/io/calibration.hpp"
#include "lcec/io/camera_info.hpp"
#include "lcec/io/image_io.hpp"
#include "lcec/io/kitti.hpp"
#include "lcec/io/lidar_bin.hpp"
#include "lcec/io/nuscenes.hpp"
#include "lcec/io/opencalib.hpp"
#include "lcec/io/overlay.hpp"
#include "lcec/io/pcd.hpp"
#include "lcec/io/sequence.hpp"
