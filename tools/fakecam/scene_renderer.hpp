#pragma once
// What the fake camera shows: a scene rendered for one frame at the exposure the camera's
// ExposureTime feature holds. Three kinds:
//   test pattern  deterministic texture + a few Gaussian "stars", the frame id stamped in
//                 the first 4 pixels; cached per geometry and exposure (cheap: benchmarks)
//   folder        16-bit or 8-bit images of a folder (PNG/TIFF/PGM), in name order, looped,
//                 scaled by exposure / reference exposure
//   sky           core/sim's SkySequence: the sky at the site, time and motion profile
// Every kind returns a full-scale CV_16UC1 frame (gain 0 dB) and its truth as JSON fields.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/sim/sky_sequence.hpp"

namespace startrack::fakecam {

struct RenderRequest {
  std::uint64_t frame_index = 0;  // 0, 1, 2, ... since the camera started
  std::uint16_t frame_id = 0;     // the GVSP block id of the frame (1..65535)
  std::int64_t utc_mid_exposure_ns = 0;
  double exposure_s = 0.0;
  double gain_factor = 1.0;  // linear, from the Gain feature (dB)
  int width = 0, height = 0, offset_x = 0, offset_y = 0;
};

struct RenderedScene {
  cv::Mat full_scale;                               // CV_16UC1, width x height
  nlohmann::json truth = nlohmann::json::object();  // merged into the frame's truth line
  bool cacheable = false;  // same request (apart from frame id) -> same pixels
};

class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;
  virtual RenderedScene render(const RenderRequest& request) = 0;
  virtual std::string describe() const = 0;
};

// reference_exposure_s: the exposure at which the pattern has its nominal levels.
std::unique_ptr<SceneRenderer> make_test_pattern(double reference_exposure_s);
// Throws InputError naming the folder when it holds no readable image.
std::unique_ptr<SceneRenderer> make_folder_renderer(const std::filesystem::path& folder,
                                                    double reference_exposure_s);
// The sky: truth in the sim source's format (plugins/sim/truth_lines.hpp). Frame times are
// the camera's wall-clock times shifted by `utc_offset_ns` (0: truth UTC = system clock).
std::unique_ptr<SceneRenderer> make_sky_renderer(std::shared_ptr<const sim::SkySequence> sky,
                                                 std::int64_t utc_offset_ns);

// The test pattern's value at (x, y) of the sensor (offsets applied by the caller), for
// exposure scale 1 (before the frame-id stamp): exported so a test can predict pixels.
std::uint16_t test_pattern_value(int sensor_x, int sensor_y);

}  // namespace startrack::fakecam
