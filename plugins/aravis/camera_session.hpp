#pragma once
// One connection to a GigE Vision camera: opened, configured (every setting written and read
// back), streaming into a buffer pool. Destroying it stops acquisition and releases every
// GObject; for a dead camera that blocks for seconds (GVCP retries), so the source destroys
// sessions on its supervisor thread, never on the acquisition thread.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "plugins/aravis/aravis_settings.hpp"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;
typedef struct _ArvBuffer ArvBuffer;

namespace startrack::plugins::aravis {

// The camera cannot be reached or stopped answering (not a configuration error).
class CameraUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the camera holds after configuration (read back).
struct AppliedSettings {
  std::string camera_id;  // "vendor model serial at address"
  std::string pixel_format;
  std::uint32_t pixel_format_code = 0;
  int width = 0, height = 0, offset_x = 0, offset_y = 0;
  double exposure_s = 0.0;     // NaN: the camera has no exposure feature
  double gain = 0.0;           // NaN: no gain feature
  double frame_rate_hz = 0.0;  // NaN: no frame-rate feature
  int packet_size = 0;
  std::int64_t packet_delay_ns = -1;  // -1: no delay feature
  std::string ptp_feature;            // "PtpEnable" / "GevIEEE1588" when the camera has one
  bool ptp_enabled = false;
  std::vector<std::string> warnings;  // optional features missing, values rounded
};

class CameraSession {
 public:
  // Throws CameraUnavailable when the camera does not answer, InputError (naming
  // key_path + key, the camera feature and the value) when a setting cannot be applied.
  CameraSession(const AravisSettings& settings, const std::string& key_path);
  ~CameraSession();
  CameraSession(const CameraSession&) = delete;
  CameraSession& operator=(const CameraSession&) = delete;

  const AppliedSettings& applied() const { return applied_; }

  ArvBuffer* pop(std::uint64_t timeout_us);  // nullptr on timeout
  void push(ArvBuffer* buffer);
  bool software_trigger();  // false when the command failed
  bool control_lost() const { return control_lost_.load(); }
  // The camera is gone: the destructor skips AcquisitionStop (GVCP retries for seconds).
  void abandon() { abandoned_ = true; }
  // "Slave", "Master", ...: the PTP status feature, "" when none or unreadable.
  std::string ptp_status();
  double ptp_offset_from_master_s();  // NaN when not available
  std::map<std::string, std::uint64_t> stream_statistics() const;

 private:
  void configure(const AravisSettings& settings, const std::string& key_path);
  static void on_control_lost(void* device, void* self);

  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  unsigned long control_lost_handler_ = 0;
  std::atomic<bool> control_lost_{false};
  std::atomic<bool> abandoned_{false};
  AppliedSettings applied_;
};

}  // namespace startrack::plugins::aravis
