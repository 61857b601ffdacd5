#pragma once
// Topic<T>, Writer<T>, Reader<T>: typed RAII wrappers of one startrack topic.
//
//   dds::Participant p;                       // CYCLONEDDS_URI decides the network
//   dds::Topic<dds::Attitude> topic(p);       // "startrack/Attitude", its QoS (qos.hpp)
//   dds::Writer<dds::Attitude> w(p, topic);
//   w.write(sample);
//   dds::Reader<dds::Attitude> r(p, topic);
//   if (r.wait(std::chrono::milliseconds(100))) for (const auto& a : r.take()) ...
//
// Declare the participant first and the topic before its writers and readers (destruction
// runs the other way). write() is thread-safe; use one Reader from one thread at a time.
// Errors throw DdsError (dds_error.hpp); creating an entity that DDS Security's permissions
// do not allow throws InputError (Participant::check_created).

#include <dds/dds.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "adapters/dds/dds_error.hpp"
#include "adapters/dds/entity.hpp"
#include "adapters/dds/participant.hpp"
#include "adapters/dds/qos.hpp"
#include "adapters/dds/status.hpp"
#include "adapters/dds/topic_traits.hpp"

namespace startrack::dds {

template <TopicType T>
class Topic {
 public:
  explicit Topic(const Participant& participant)
      : entity_(participant.check_created(
            dds_create_topic(participant.handle(), TopicTraits<T>::descriptor(),
                             TopicTraits<T>::kName, topic_qos(TopicTraits<T>::kId).get(), nullptr),
            std::string("dds_create_topic(") + TopicTraits<T>::kName + ")")) {}
  dds_entity_t handle() const { return entity_.handle(); }
  static constexpr const char* name() { return TopicTraits<T>::kName; }

 private:
  Entity entity_;
};

// The QoS of `topic` with history keep-last `depth`.
inline Qos deeper_history(TopicId topic, std::int32_t depth) {
  Qos qos = topic_qos(topic);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, depth);
  return qos;
}

template <TopicType T>
class Writer {
 public:
  Writer(const Participant& participant, const Topic<T>& topic)
      : entity_(participant.check_created(
            dds_create_writer(participant.handle(), topic.handle(),
                              topic_qos(TopicTraits<T>::kId).get(), nullptr),
            std::string("dds_create_writer(") + TopicTraits<T>::kName + ")")) {}

  // The same with a deeper writer history (keep last `history_depth` per instance): every
  // sample of a burst reaches a live reliable reader instead of the latest replacing the
  // unacknowledged ones; a late joiner then gets up to that many per instance, last = current.
  Writer(const Participant& participant, const Topic<T>& topic, std::int32_t history_depth)
      : entity_(participant.check_created(
            dds_create_writer(participant.handle(), topic.handle(),
                              deeper_history(TopicTraits<T>::kId, history_depth).get(), nullptr),
            std::string("dds_create_writer(") + TopicTraits<T>::kName + ")")) {}

  // Publishes one sample (a reliable topic may block up to kReliableMaxBlocking when a
  // reader is behind, then throws DdsError "Timeout").
  void write(const T& sample) {
    check(dds_write(entity_.handle(), &sample),
          std::string("dds_write(") + TopicTraits<T>::kName + ")");
  }

  std::uint32_t matched_readers() const { return dds::matched_readers(entity_.handle()); }
  bool wait_for_readers(std::uint32_t count, std::chrono::milliseconds timeout) const {
    return wait_for_matched_readers(entity_.handle(), count, timeout);
  }
  // Readers refused for incompatible QoS.
  std::uint32_t incompatible_qos_count() const {
    return offered_incompatible_qos_count(entity_.handle());
  }
  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
};

template <TopicType T>
class Reader {
 public:
  Reader(const Participant& participant, const Topic<T>& topic)
      : entity_(participant.check_created(
            dds_create_reader(participant.handle(), topic.handle(),
                              topic_qos(TopicTraits<T>::kId).get(), nullptr),
            std::string("dds_create_reader(") + TopicTraits<T>::kName + ")")),
        waitset_(check(dds_create_waitset(participant.handle()), "dds_create_waitset")),
        condition_(check(dds_create_readcondition(entity_.handle(), DDS_ANY_STATE),
                         "dds_create_readcondition")) {
    check(dds_waitset_attach(waitset_.handle(), condition_.handle(), 0), "dds_waitset_attach");
  }
  // The same with a deeper reader history (keep last `history_depth` per instance), for a
  // reader that must see every state change of a keep-last-1 topic (tests, the monitor).
  // History is not a request-offered QoS, so it still matches every startrack writer.
  Reader(const Participant& participant, const Topic<T>& topic, std::int32_t history_depth)
      : entity_(participant.check_created(
            dds_create_reader(participant.handle(), topic.handle(),
                              deeper_history(TopicTraits<T>::kId, history_depth).get(), nullptr),
            std::string("dds_create_reader(") + TopicTraits<T>::kName + ")")),
        waitset_(check(dds_create_waitset(participant.handle()), "dds_create_waitset")),
        condition_(check(dds_create_readcondition(entity_.handle(), DDS_ANY_STATE),
                         "dds_create_readcondition")) {
    check(dds_waitset_attach(waitset_.handle(), condition_.handle(), 0), "dds_waitset_attach");
  }
  ~Reader() {
    if (waitset_ && condition_) (void)dds_waitset_detach(waitset_.handle(), condition_.handle());
  }
  Reader(Reader&&) noexcept = default;

  // Waits until at least one sample is in the reader's cache, or `timeout` passes. Returns
  // true when there is something to take (which may still be only a dispose notice).
  bool wait(std::chrono::nanoseconds timeout) {
    const dds_return_t rc = dds_waitset_wait(waitset_.handle(), nullptr, 0,
                                             static_cast<dds_duration_t>(timeout.count()));
    return check(rc, std::string("dds_waitset_wait(") + TopicTraits<T>::kName + ")") > 0;
  }

  // Takes (removes) up to `max` samples with data, oldest first; dispose and unregister
  // notices are removed and not returned. Loans are returned before it returns. `writers`
  // (optional): the publication handle of each returned sample's writer, same order.
  std::vector<T> take(std::size_t max = 256,
                      std::vector<dds_instance_handle_t>* writers = nullptr) {
    std::vector<T> out;
    constexpr std::size_t kBatch = 32;
    std::array<void*, kBatch> buffers{};
    std::array<dds_sample_info_t, kBatch> infos{};
    while (out.size() < max) {
      const std::size_t want = std::min(kBatch, max - out.size());
      buffers[0] = nullptr;  // borrow Cyclone's buffers
      const dds_return_t n = check(dds_take(entity_.handle(), buffers.data(), infos.data(), want,
                                            static_cast<std::uint32_t>(want)),
                                   std::string("dds_take(") + TopicTraits<T>::kName + ")");
      for (dds_return_t k = 0; k < n; ++k) {
        const auto i = static_cast<std::size_t>(k);
        if (!infos[i].valid_data) continue;
        out.push_back(*static_cast<const T*>(buffers[i]));
        if (writers != nullptr) writers->push_back(infos[i].publication_handle);
      }
      if (n > 0) check(dds_return_loan(entity_.handle(), buffers.data(), n), "dds_return_loan");
      if (static_cast<std::size_t>(n) < want) break;
    }
    return out;
  }

  std::uint32_t matched_writers() const { return dds::matched_writers(entity_.handle()); }
  // The writer `publication` (from take's `writers`) is matched and alive (status.hpp).
  bool writer_alive(dds_instance_handle_t publication) const {
    return dds::writer_alive(entity_.handle(), publication);
  }
  bool wait_for_writers(std::uint32_t count, std::chrono::milliseconds timeout) const {
    return wait_for_matched_writers(entity_.handle(), count, timeout);
  }
  // Writers refused for incompatible QoS (e.g. a reliable reader against best-effort data).
  std::uint32_t incompatible_qos_count() const {
    return requested_incompatible_qos_count(entity_.handle());
  }
  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
  Entity waitset_;
  Entity condition_;
};

}  // namespace startrack::dds
