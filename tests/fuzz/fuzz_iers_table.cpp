// libFuzzer target: arbitrary bytes as an IERS finals2000A table (core/astro/earth_orientation:
// IersTable::load_finals2000a, the path of time.iers_file), and every table it accepts
// interpolated at its ends, its middle and just outside it. The only acceptable outcomes are
// values or startrack::InputError.
#include <cstddef>
#include <cstdint>
#include <span>

#include "core/astro/earth_orientation.hpp"
#include "core/common/input_error.hpp"
#include "tests/fuzz/fuzz_temp_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace startrack;
  try {
    const astro::IersTable table = astro::IersTable::load_finals2000a(
        fuzz::write_temp_input("iers", std::span<const std::uint8_t>(data, size)));
    const double first = table.first_mjd(), last = table.last_mjd();
    for (const double mjd : {first, last, 0.5 * (first + last), first - 0.25, last + 0.25}) {
      const astro::TwoPartJd utc{2400000.5, mjd};
      try {
        (void)table.at(utc);
        (void)astro::time_scales_from_iers(utc, table);
      } catch (const InputError&) {
      }
    }
  } catch (const InputError&) {
  }
  return 0;
}
