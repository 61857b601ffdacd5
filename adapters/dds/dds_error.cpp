#include "adapters/dds/dds_error.hpp"

namespace startrack::dds {

DdsError::DdsError(std::string_view what, dds_return_t retcode)
    : std::runtime_error(std::string(what) + ": " + dds_strretcode(retcode) + " (retcode " +
                         std::to_string(retcode) + ")"),
      retcode_(retcode) {}

dds_return_t check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

}  // namespace startrack::dds
