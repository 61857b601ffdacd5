#pragma once
// The client side of a CalibrationRequest (cmd_calibrate_remote.cpp), shared by
// `startrack calibrate --remote` and `startrack calibration rollback`: publish one request,
// follow startrack/CalibrationStatus for its request id to the final state, print it.
//
// Exit codes (the one set of both commands): 0 applied (or dry run done; a cancel:
// cancelled), 4 rejected (a cancel: not running), 5 failed, 6 timeout (no daemon matched, or
// no final state in time), 7 daemon lost (its CalibrationStatus writer lost liveliness before
// a final state), 130 interrupted (the daemon goes on).

#include <dds/dds.h>

#include <cstddef>
#include <optional>
#include <string>

#include "adapters/dds/bounded_string.hpp"
#include "adapters/dds/security_files.hpp"
#include "adapters/dds/topic_traits.hpp"
#include "core/common/input_error.hpp"

namespace startrack::cli {

inline constexpr int kExitRejected = 4;
inline constexpr int kExitFailed = 5;
inline constexpr int kExitTimeout = 6;
inline constexpr int kExitDaemonLost = 7;
inline constexpr int kExitInterrupted = 130;

struct FollowOptions {
  double timeout_s = 600.0;       // in all
  double match_timeout_s = 10.0;  // for the daemon to subscribe
  std::optional<dds_domainid_t> domain;
  std::optional<dds::SecurityFiles> security;  // the DDS Security identity; nullopt = unsecured
  bool json = false;                           // the final status as one JSON line
  std::string description;  // after "request ID sent to SENSOR", e.g. "(rollback to cal-...)"
};

// Fills a bounded string of the request, refusing (rather than cutting) a value that does not
// fit; `option` names where the value came from.
template <std::size_t N>
void fill_bounded(char (&dst)[N], const std::string& value, const char* option) {
  if (dds::copy_bounded(dst, value)) {
    throw_bad_value("value", "\"" + value + "\"", option,
                    "is longer than " + std::to_string(N - 1) + " bytes (the IDL bound)");
  }
}

// "USER@host".
std::string default_requester();

// "req-YYYYMMDDThhmmssZ-<8 hex>": unique enough across requesters (random part), sortable.
std::string fresh_request_id();

// Publishes `request` (its sensor_id and request_id set) and follows its status; returns the
// exit code above. Throws DdsError when DDS cannot be set up.
int send_and_follow(const dds::CalibrationRequest& request, const FollowOptions& options);

}  // namespace startrack::cli
