// libFuzzer harness for the float32 scan readers: the input is read both as a KITTI
// Velodyne .bin (x y z reflectance) and as a nuScenes .pcd.bin (x y z intensity ring).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_input.hpp"
#include "lcec/io/lidar_bin.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = lcec::fuzz::write_scratch("scan.bin", data, size);
  lcec::fuzz::read_or_refuse([&] { lcec::read_velodyne_bin(path); });
  lcec::fuzz::read_or_refuse([&] {
    std::vector<std::uint16_t> rings;
    lcec::read_nuscenes_bin(path, &rings);
  });
  return 0;
}
