#include "adapters/dds/qos.hpp"

namespace startrack::dds {

Qos topic_qos(TopicId topic) {
  Qos q;
  switch (topic) {
    case TopicId::kAttitude:
      // Sensor data: a late sample is worth less than the next one; never block the
      // publisher or make it resend to a slow consumer.
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kAttitudeDepth);
      break;
    case TopicId::kCalibrationRequest:
      // A command: it must arrive, but only to daemons running when it was sent (a daemon
      // that starts later must not replay an old request).
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kReliableMaxBlocking);
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kRequestDepth);
      break;
    case TopicId::kCalibrationStatus:
      // State, as below; and a writer's liveliness lease of kStatusLivelinessLease, so that a
      // requester sees a daemon that died (kill -9, power) within that time, not only after
      // the participant's 10 s discovery lease (`startrack calibrate --remote`, exit 7).
      dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, kStatusLivelinessLease);
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kReliableMaxBlocking);
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicId::kSensorHealth:
    case TopicId::kShipPosition:
      // State: a late subscriber gets the current state of each sensor at once.
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kReliableMaxBlocking);
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
      break;
    case TopicId::kBaseAttitude:
      // A stream interpolated sample to sample: a lost sample is a gap (the frames about it
      // lose their reference), so reliable; volatile: a daemon starting later has no use for
      // old samples (they would be stale); kBaseAttitudeDepth covers a reader's poll period.
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, kReliableMaxBlocking);
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kBaseAttitudeDepth);
      break;
  }
  return q;
}

}  // namespace startrack::dds
