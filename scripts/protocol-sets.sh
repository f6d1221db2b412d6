# Sourced by prior-protocol.sh and quality-protocol.sh: the lcec-calibrate arguments of each
# named set of the protocols, with the data under $data.
# shellcheck shell=bash
args_of() {
  case $1 in
    raw-tune) echo "--kitti-raw $data/kitti_raw_2011_09_26 --frames 0:5" ;;
    raw-report) echo "--kitti-raw $data/kitti_raw_2011_09_26 --frames 5:10" ;;
    360-tune) echo "--kitti360 $data/kitti360_2013_05_28 --frames 0:5" ;;
    360-report) echo "--kitti360 $data/kitti360_2013_05_28 --frames 5:10" ;;
    object) echo "--kitti-object $data/kitti_object/training --ids 000001" ;;
    pjlab-auto) echo "--pcd $data/pjlab_opencalib/scene_auto/calib.pcd --image $data/pjlab_opencalib/scene_auto/calib.png --intrinsics $data/pjlab_opencalib/scene_auto/center_camera-intrinsic.json --extrinsics $data/pjlab_opencalib/scene_auto/top_center_lidar-to-center_camera-extrinsic.json" ;;
    pjlab-manual) echo "--pcd $data/pjlab_opencalib/scene_manual/0.pcd --image $data/pjlab_opencalib/scene_manual/0.png --intrinsics $data/pjlab_opencalib/scene_manual/center_camera-intrinsic.json --extrinsics $data/pjlab_opencalib/scene_manual/top_center_lidar-to-center_camera-extrinsic.json" ;;
    nuscenes) echo "--nuscenes $data/nuscenes_mini_sample --camera CAM_FRONT" ;;
    sim) echo "--scenes 10" ;;
    sim32) echo "--scenes 10 --beams 32" ;;
    sim16) echo "--scenes 10 --beams 16" ;;
    sim-vehicle) echo "--scenes 10 --rig vehicle" ;;
    sim-side) echo "--scenes 10 --rig side" ;;
    sim-rear) echo "--scenes 10 --rig rear" ;;
    *) echo "protocol: unknown set '$1'" >&2; return 1 ;;
  esac
}
