#include "adapters/dds/status.hpp"

#include <algorithm>
#include <thread>
#include <vector>

#include "adapters/dds/dds_error.hpp"

namespace startrack::dds {

namespace {

template <typename Count>
bool poll_until(Count count_now, std::uint32_t count, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (count_now() >= count) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace

std::uint32_t matched_readers(dds_entity_t writer) {
  dds_publication_matched_status_t s{};
  check(dds_get_publication_matched_status(writer, &s), "dds_get_publication_matched_status");
  return s.current_count;
}

std::uint32_t matched_writers(dds_entity_t reader) {
  dds_subscription_matched_status_t s{};
  check(dds_get_subscription_matched_status(reader, &s), "dds_get_subscription_matched_status");
  return s.current_count;
}

bool writer_alive(dds_entity_t reader, dds_instance_handle_t publication) {
  // Matched publications first (a writer whose proxy was removed is no longer listed), then
  // liveliness: a listed writer whose lease ran out is not alive (the last change names it,
  // or alive_count fell to 0).
  std::vector<dds_instance_handle_t> handles(64);
  for (;;) {
    const dds_return_t n =
        check(dds_get_matched_publications(reader, handles.data(), handles.size()),
              "dds_get_matched_publications");
    if (static_cast<std::size_t>(n) <= handles.size()) {
      handles.resize(static_cast<std::size_t>(n));
      break;
    }
    handles.resize(static_cast<std::size_t>(n));
  }
  if (std::find(handles.begin(), handles.end(), publication) == handles.end()) return false;
  dds_liveliness_changed_status_t l{};
  check(dds_get_liveliness_changed_status(reader, &l), "dds_get_liveliness_changed_status");
  // (Reading the status resets its change counts: only this function reads it.)
  if (l.not_alive_count_change > 0 && l.last_publication_handle == publication) return false;
  return l.alive_count > 0;
}

bool wait_for_matched_readers(dds_entity_t writer, std::uint32_t count,
                              std::chrono::milliseconds timeout) {
  return poll_until([writer] { return matched_readers(writer); }, count, timeout);
}

bool wait_for_matched_writers(dds_entity_t reader, std::uint32_t count,
                              std::chrono::milliseconds timeout) {
  return poll_until([reader] { return matched_writers(reader); }, count, timeout);
}

std::uint32_t offered_incompatible_qos_count(dds_entity_t writer) {
  dds_offered_incompatible_qos_status_t s{};
  check(dds_get_offered_incompatible_qos_status(writer, &s),
        "dds_get_offered_incompatible_qos_status");
  return s.total_count;
}

std::uint32_t requested_incompatible_qos_count(dds_entity_t reader) {
  dds_requested_incompatible_qos_status_t s{};
  check(dds_get_requested_incompatible_qos_status(reader, &s),
        "dds_get_requested_incompatible_qos_status");
  return s.total_count;
}

}  // namespace startrack::dds
