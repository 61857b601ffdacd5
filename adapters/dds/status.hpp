#pragma once
// Communication status of a writer or reader: how many peers it is matched with, and
// whether a peer was refused for incompatible QoS (the first thing to check when nothing
// arrives). Used by tests, by the daemon's READY condition and by the CLI.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>

namespace startrack::dds {

// Readers currently matched with `writer` (publication-matched current count).
std::uint32_t matched_readers(dds_entity_t writer);

// Writers currently matched with `reader` (subscription-matched current count).
std::uint32_t matched_writers(dds_entity_t reader);

// Waits until `writer` has at least `count` matched readers (or `reader` that many matched
// writers), polling every 5 ms. Returns false on timeout.
bool wait_for_matched_readers(dds_entity_t writer, std::uint32_t count,
                              std::chrono::milliseconds timeout);
bool wait_for_matched_writers(dds_entity_t reader, std::uint32_t count,
                              std::chrono::milliseconds timeout);

// Whether the writer with instance handle `publication` (a sample's publication_handle) is
// still matched with `reader` and alive: false once its process is gone (its liveliness
// lease, or the participant's, expired; or it left). For a requester that must know its
// daemon is still there.
bool writer_alive(dds_entity_t reader, dds_instance_handle_t publication);

// Peers refused so far because their QoS did not fit: readers refused by `writer`
// (offered-incompatible), writers refused by `reader` (requested-incompatible).
std::uint32_t offered_incompatible_qos_count(dds_entity_t writer);
std::uint32_t requested_incompatible_qos_count(dds_entity_t reader);

}  // namespace startrack::dds
