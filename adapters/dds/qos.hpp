#pragma once
// The QoS of every startrack topic, in one place (docs/interfaces.md gives the reasons).
//
//   topic                         reliability  durability       history
//   startrack/Attitude            best effort  volatile         keep last kAttitudeDepth
//   startrack/CalibrationRequest  reliable     volatile         keep last kRequestDepth
//   startrack/CalibrationStatus   reliable     transient-local  keep last 1 (per sensor),
//                                 liveliness automatic, lease kStatusLivelinessLease
//   startrack/SensorHealth        reliable     transient-local  keep last 1 (per sensor)
//   startrack/ShipPosition        reliable     transient-local  keep last 1 (per sensor)
//   startrack/BaseAttitude        reliable     volatile         keep last kBaseAttitudeDepth
//                                                               (per base)
//
// The same QoS is set on the topic, on every writer and on every reader, so any startrack
// writer matches any startrack reader; a subscriber built on another DDS implementation
// must request no more than this (e.g. a reliable Attitude reader never matches).

#include <dds/dds.h>

#include <cstdint>

namespace startrack::dds {

enum class TopicId {
  kAttitude,
  kCalibrationRequest,
  kCalibrationStatus,
  kSensorHealth,
  kShipPosition,
  kBaseAttitude
};

inline constexpr std::int32_t kAttitudeDepth = 8;  // samples kept per sensor for a slow reader
inline constexpr std::int32_t kRequestDepth = 16;  // requests kept per sensor (a burst)
// BaseAttitude samples kept per base: 0.3 s of a 200 Hz INS, 1.3 s at 50 Hz, for a reader
// that takes them every few tens of ms.
inline constexpr std::int32_t kBaseAttitudeDepth = 64;
inline constexpr dds_duration_t kReliableMaxBlocking = DDS_MSECS(100);  // write() may block
// CalibrationStatus writers: automatic liveliness with this lease (asserted by Cyclone for
// the participant); a reader sees the writer lost within about this time after its process
// stopped without a goodbye. A reader from another DDS must request no shorter lease.
inline constexpr dds_duration_t kStatusLivelinessLease = DDS_SECS(2);

// An owned dds_qos_t (move-only).
class Qos {
 public:
  Qos() : qos_(dds_create_qos()) {}
  ~Qos() {
    if (qos_ != nullptr) dds_delete_qos(qos_);
  }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& other) noexcept : qos_(other.qos_) { other.qos_ = nullptr; }
  Qos& operator=(Qos&&) = delete;
  const dds_qos_t* get() const { return qos_; }
  dds_qos_t* get() { return qos_; }

 private:
  dds_qos_t* qos_;
};

// The QoS of `topic` (topic, writer and reader alike).
Qos topic_qos(TopicId topic);

}  // namespace startrack::dds
