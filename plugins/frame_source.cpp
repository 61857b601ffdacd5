#include "plugins/frame_source.hpp"

namespace startrack::plugins {

const char* to_string(FrameTimeSource source) {
  switch (source) {
    case FrameTimeSource::kSimulated:
      return "simulated";
    case FrameTimeSource::kPtp:
      return "ptp";
    case FrameTimeSource::kHostCorrected:
      return "host_corrected";
    case FrameTimeSource::kFile:
      return "file";
  }
  return "unknown";
}

const char* to_string(CameraState state) {
  switch (state) {
    case CameraState::kConnecting:
      return "connecting";
    case CameraState::kStreaming:
      return "streaming";
    case CameraState::kLost:
      return "lost";
    case CameraState::kReconnecting:
      return "reconnecting";
    case CameraState::kFinished:
      return "finished";
  }
  return "unknown";
}

}  // namespace startrack::plugins
