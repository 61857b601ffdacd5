#pragma once
// Errors of the Cyclone DDS C API as exceptions.
//
// Every dds_* call of the wrappers goes through check(): a negative return code becomes a
// DdsError whose message names the call and gives Cyclone's text for the code
// (dds_strretcode), e.g. "dds_create_writer(startrack/Attitude): Inconsistent policy".

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace startrack::dds {

class DdsError : public std::runtime_error {
 public:
  DdsError(std::string_view what, dds_return_t retcode);
  dds_return_t retcode() const { return retcode_; }

 private:
  dds_return_t retcode_;
};

// Returns `rc` when it is >= 0 (a count, or an entity handle); throws DdsError otherwise.
// `what` names the call and its subject, for the message.
dds_return_t check(dds_return_t rc, std::string_view what);

}  // namespace startrack::dds
