// calib.json (io/calib.hpp, io/json.hpp): any bytes either parse into a calibration whose
// invariants hold, or throw mvp::Error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "mvp/io/calib.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const mvp::io::FrameCalib calib = mvp::io::parse_calib_json(text, "calib.json");
    if (calib.cameras.empty()) std::abort();
    for (const mvp::io::CameraCalib& c : calib.cameras)
      if (!mvp::io::is_portable_name(c.name) || c.size.width <= 0 || c.size.height <= 0 ||
          std::int64_t{c.size.width} * c.size.height > mvp::io::max_camera_pixels)
        std::abort();
  } catch (const mvp::Error&) {
  }
  return 0;
}
