#pragma once
// A GigE Vision camera on Aravis' fake-camera API (ArvGvFakeCamera): real GVCP control and
// GVSP streaming on a local address (127.0.0.1), with our GenICam description
// (genicam_xml.hpp) and frames from a SceneRenderer. The camera's ExposureTime, Gain and
// PixelFormat features drive the rendering: the renderer renders at the exposure, the gain
// scales the ADU (10^(dB/20)), the pixel format sets the packing (pixel_packing.hpp).
//
// Threads: Aravis' GVCP and GVSP threads run inside; the fill callback renders on the GVSP
// thread. Destroying the object stops serving at once (like pulling the cable: no message).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "tools/fakecam/genicam_xml.hpp"
#include "tools/fakecam/scene_renderer.hpp"

typedef struct _ArvGvFakeCamera ArvGvFakeCamera;
typedef struct _ArvBuffer ArvBuffer;

namespace startrack::fakecam {

struct FakeCameraOptions {
  std::string address = "127.0.0.1";  // listening address (GVCP port 3956)
  std::string serial = "STARTRACK-FAKE";
  GenicamOptions genicam;
  int sensor_width = 1024;
  int sensor_height = 1024;
  std::string pixel_format = "Mono16";  // at power-up; the client may change it
  double frame_rate_hz = 10.0;
  double exposure_s = 0.1;
  double gain_db = 0.0;
  double packet_loss_fraction = 0.0;  // of GVSP packets, dropped at random in [0, 1)
  std::filesystem::path truth_path;   // JSON lines, one per frame; empty: none
  bool truth_append = false;          // append (a restarted camera) instead of truncating
  int history_frames = 0;             // last frames kept for sent_frame() (tests)
};

// What went out for one frame (history_frames > 0).
struct SentFrame {
  std::uint64_t frame_index = 0;
  std::uint16_t frame_id = 0;
  std::uint32_t pixel_format = 0;
  cv::Mat values;  // decoded pixel values: CV_8UC1 (Mono8) or CV_16UC1
  double exposure_s = 0.0;
  double gain_db = 0.0;
};

class FakeCamera {
 public:
  // Throws InputError for invalid options and when the address cannot be served.
  FakeCamera(FakeCameraOptions options, std::unique_ptr<SceneRenderer> renderer);
  ~FakeCamera();
  FakeCamera(const FakeCamera&) = delete;
  FakeCamera& operator=(const FakeCamera&) = delete;

  std::uint64_t frames_produced() const;  // fill callbacks run so far
  // Ends the running acquisition from the camera's side (as if AcquisitionStop had been
  // written): the frames produced so far are all on the wire when it returns.
  void stop_acquisition();
  // The frame_index-th frame produced (0 = first since the camera started).
  std::optional<SentFrame> sent_frame(std::uint64_t frame_index) const;
  std::string describe() const;
  const FakeCameraOptions& options() const { return options_; }

 private:
  static void fill(ArvBuffer* buffer, void* self, std::uint32_t exposure_us, std::uint32_t gain,
                   std::uint32_t pixel_format);
  void fill_frame(ArvBuffer* buffer, std::uint32_t exposure_us, std::uint32_t gain_centi_db,
                  std::uint32_t pixel_format);

  FakeCameraOptions options_;
  std::unique_ptr<SceneRenderer> renderer_;
  std::filesystem::path genicam_path_;
  ArvGvFakeCamera* camera_ = nullptr;
  mutable std::mutex mutex_;  // everything below
  std::uint64_t frames_produced_ = 0;
  std::map<std::uint64_t, SentFrame> history_;  // by frame index
  std::ofstream truth_;
  std::int64_t render_estimate_ns_ = 0;  // fill thread only
};

}  // namespace startrack::fakecam
