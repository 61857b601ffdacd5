#include "adapters/dds/enum_names.hpp"

#include <array>

#include "core/common/input_error.hpp"

namespace startrack::dds {

namespace {

template <std::size_t N>
std::string name_of(const std::array<const char*, N>& names, int value) {
  if (value >= 0 && static_cast<std::size_t>(value) < N)
    return names[static_cast<std::size_t>(value)];
  return "unknown(" + std::to_string(value) + ")";
}

constexpr std::array<const char*, 4> kAttitudeStatus{"valid", "no_stars", "not_identified",
                                                     "degraded"};
constexpr std::array<const char*, 2> kAttitudeMode{"lost_in_space", "tracking"};
constexpr std::array<const char*, 4> kTimeSource{"simulated", "ptp", "host_corrected", "file"};
constexpr std::array<const char*, 2> kCalibrationMode{"optical", "leading"};
constexpr std::array<const char*, 8> kCalibrationState{
    "idle", "collecting", "fitting", "validating", "applied", "rejected", "failed", "dry_run_done"};
constexpr std::array<const char*, 5> kCameraState{"connecting", "streaming", "lost", "reconnecting",
                                                  "finished"};

}  // namespace

std::string to_string(startrack_AttitudeStatus v) {
  return name_of(kAttitudeStatus, v);
}
std::string to_string(startrack_AttitudeMode v) {
  return name_of(kAttitudeMode, v);
}
std::string to_string(startrack_FrameTimeSource v) {
  return name_of(kTimeSource, v);
}
std::string to_string(startrack_CalibrationMode v) {
  return name_of(kCalibrationMode, v);
}
std::string to_string(startrack_CalibrationState v) {
  return name_of(kCalibrationState, v);
}
std::string to_string(startrack_CameraState v) {
  return name_of(kCameraState, v);
}

startrack_CalibrationMode calibration_mode_from_string(std::string_view text,
                                                       std::string_view source) {
  if (text == "optical") return startrack_CALIBRATION_OPTICAL;
  if (text == "leading") return startrack_CALIBRATION_LEADING;
  throw_bad_value("calibration mode", text, source, "is not one of optical, leading");
}

bool is_final(startrack_CalibrationState v) {
  return v == startrack_CALIBRATION_APPLIED || v == startrack_CALIBRATION_REJECTED ||
         v == startrack_CALIBRATION_FAILED || v == startrack_CALIBRATION_DRY_RUN_DONE;
}

}  // namespace startrack::dds
