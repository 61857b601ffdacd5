#include "adapters/fits/observation_keywords.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/common/units.hpp"

namespace startrack::adapters {

namespace {

// The value of keyword `name` when the header has it (an empty value counts as present).
const FitsCard* find_card(const LoadedImage& image, std::string_view name) {
  for (const FitsCard& c : image.header) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::string trimmed(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return std::string(s);
}

[[noreturn]] void malformed(const std::string& file, std::string_view keyword,
                            const std::string& value, std::string_view problem) {
  std::ostringstream m;
  m << file << ": keyword " << keyword << " = '" << value << "': " << problem;
  throw InputError(m.str());
}

// A whole-text finite number, or nothing.
std::optional<double> parse_number(const std::string& text) {
  if (text.empty()) return std::nullopt;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (*begin == '+') ++begin;  // from_chars does not take a leading '+'
  double v = 0.0;
  const auto r = std::from_chars(begin, end, v);
  if (r.ec != std::errc() || r.ptr != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<double> number_keyword(const LoadedImage& image, const std::string& file,
                                     std::string_view keyword) {
  const FitsCard* c = find_card(image, keyword);
  if (c == nullptr) return std::nullopt;
  const std::string v = trimmed(c->value);
  const auto x = parse_number(v);
  if (!x) malformed(file, keyword, c->value, "not a finite number");
  return x;
}

// Degrees as a number ("38.5222") or sexagesimal text ("+38 31 20", "-121:23:40.5").
std::optional<double> angle_keyword(const LoadedImage& image, const std::string& file,
                                    std::string_view keyword) {
  const FitsCard* c = find_card(image, keyword);
  if (c == nullptr) return std::nullopt;
  const std::string v = trimmed(c->value);
  if (const auto x = parse_number(v)) return x;
  std::string s = v;
  for (char& ch : s) {
    if (ch == ':') ch = ' ';
  }
  bool negative = false;
  std::size_t start = 0;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    negative = s[0] == '-';
    start = 1;
  }
  std::istringstream in(s.substr(start));
  std::vector<std::string> parts;
  for (std::string p; in >> p;) parts.push_back(p);
  if (parts.empty() || parts.size() > 3) {
    malformed(file, keyword, c->value, "not an angle (deg, or \"d m s\" / \"d:m:s\")");
  }
  double deg = 0.0, scale = 1.0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const auto x = parse_number(parts[k]);
    if (!x || *x < 0.0 || (k > 0 && *x >= 60.0) || (k + 1 < parts.size() && *x != std::floor(*x))) {
      malformed(file, keyword, c->value, "not an angle (deg, or \"d m s\" / \"d:m:s\")");
    }
    deg += *x / scale;
    scale *= 60.0;
  }
  return negative ? -deg : deg;
}

// An ISO 8601 UTC time.
std::optional<astro::TwoPartJd> time_keyword(const LoadedImage& image, const std::string& file,
                                             std::string_view keyword) {
  const FitsCard* c = find_card(image, keyword);
  if (c == nullptr) return std::nullopt;
  const std::string v = trimmed(c->value);
  // FITS dates are "YYYY-MM-DD[Thh:mm:ss[.s...]]"; insist on the four-digit year and the
  // dashes, so the old "DD/MM/YY" form and garbage are errors, not a guess.
  const bool shaped = v.size() >= 10 && std::isdigit(static_cast<unsigned char>(v[0])) &&
                      std::isdigit(static_cast<unsigned char>(v[3])) && v[4] == '-' && v[7] == '-';
  if (!shaped) malformed(file, keyword, c->value, "not an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss)");
  try {
    return astro::parse_utc_iso8601(v, file + " keyword " + std::string(keyword));
  } catch (const InputError&) {
    malformed(file, keyword, c->value, "not an ISO 8601 UTC time (YYYY-MM-DDThh:mm:ss)");
  }
}

double seconds_between(astro::TwoPartJd a, astro::TwoPartJd b) {
  return ((a.jd1 - b.jd1) + (a.jd2 - b.jd2)) * kSecondsPerDay;
}

}  // namespace

ObservationKeywords read_observation_keywords(const LoadedImage& image, const std::string& file) {
  ObservationKeywords k;
  if (image.header.empty()) return k;

  if (const FitsCard* ts = find_card(image, "TIMESYS")) {
    const std::string v = trimmed(ts->value);
    if (v != "UTC") malformed(file, "TIMESYS", ts->value, "only UTC time stamps are read");
  }
  k.exposure_s = number_keyword(image, file, "EXPTIME");
  const char* exposure_keyword = "EXPTIME";
  if (!k.exposure_s) {
    k.exposure_s = number_keyword(image, file, "EXPOSURE");
    exposure_keyword = "EXPOSURE";
  }
  if (k.exposure_s && !(*k.exposure_s >= 0.0 && *k.exposure_s <= 86400.0)) {
    malformed(file, exposure_keyword, find_card(image, exposure_keyword)->value,
              "an exposure must lie in [0, 86400] s");
  }
  const auto avg = time_keyword(image, file, "DATE-AVG");
  const auto obs = time_keyword(image, file, "DATE-OBS");
  std::optional<astro::TwoPartJd> from_start;
  if (obs) {
    from_start = *obs;
    if (k.exposure_s) from_start->jd2 += 0.5 * *k.exposure_s / kSecondsPerDay;
  }
  if (avg) {
    k.utc_mid = avg;
    k.time_source = "DATE-AVG";
    if (from_start && k.exposure_s && std::fabs(seconds_between(*avg, *from_start)) > 1.0) {
      std::ostringstream m;
      m << file << ": keyword DATE-AVG = '" << find_card(image, "DATE-AVG")->value
        << "' and DATE-OBS = '" << find_card(image, "DATE-OBS")->value << "' + " << exposure_keyword
        << "/2 = " << *k.exposure_s / 2 << " s disagree by " << seconds_between(*avg, *from_start)
        << " s (DATE-OBS is the start of the exposure)";
      throw InputError(m.str());
    }
  } else if (from_start) {
    k.utc_mid = from_start;
    k.time_source = k.exposure_s
                        ? std::string("DATE-OBS + ") + exposure_keyword + "/2"
                        : std::string("DATE-OBS (no exposure time: taken as mid-exposure)");
  }

  k.dut1_s = number_keyword(image, file, "DUT1");
  if (k.dut1_s && !(std::fabs(*k.dut1_s) <= astro::kMaxAbsDut1_s)) {
    malformed(file, "DUT1", find_card(image, "DUT1")->value, "|UT1 - UTC| must be <= 0.9 s");
  }

  // Site: OBSGEO-B/-L/-H and SITELAT/SITELONG/SITEELEV.
  struct SiteSet {
    std::optional<double> lat_deg, lon_deg, height_m;
    const char* names;
    const char* lat_key;
    const char* lon_key;
  };
  SiteSet geo{angle_keyword(image, file, "OBSGEO-B"),
              angle_keyword(image, file, "OBSGEO-L"),
              number_keyword(image, file, "OBSGEO-H"),
              "OBSGEO-B/-L/-H",
              "OBSGEO-B",
              "OBSGEO-L"};
  SiteSet site{angle_keyword(image, file, "SITELAT"),
               angle_keyword(image, file, "SITELONG"),
               number_keyword(image, file, "SITEELEV"),
               "SITELAT/SITELONG/SITEELEV",
               "SITELAT",
               "SITELONG"};
  std::optional<astro::Site> sites[2];
  SiteSet* sets[2] = {&geo, &site};
  for (int i = 0; i < 2; ++i) {
    SiteSet& s = *sets[i];
    if (s.lat_deg.has_value() != s.lon_deg.has_value()) {
      throw InputError(file + ": keyword " + (s.lat_deg ? s.lat_key : s.lon_key) +
                       " is there without " + (s.lat_deg ? s.lon_key : s.lat_key) +
                       ": a site needs both");
    }
    if (!s.lat_deg) continue;
    sites[i] = astro::make_site_deg(*s.lon_deg, *s.lat_deg, s.height_m.value_or(0.0),
                                    file + " keywords " + s.names);
  }
  if (sites[0] && sites[1]) {
    const double dlat_arcsec = rad_to_arcsec(sites[0]->latitude_rad - sites[1]->latitude_rad);
    const double dlon_arcsec =
        rad_to_arcsec(std::remainder(sites[0]->longitude_rad - sites[1]->longitude_rad, 2.0 * kPi));
    const double dh_m = sites[0]->height_m - sites[1]->height_m;
    if (std::fabs(dlat_arcsec) > 2.0 || std::fabs(dlon_arcsec) > 2.0 || std::fabs(dh_m) > 10.0) {
      std::ostringstream m;
      m << file << ": conflicting site keywords: OBSGEO-B/-L/-H = " << *geo.lat_deg << ", "
        << *geo.lon_deg << ", " << geo.height_m.value_or(0.0)
        << " but SITELAT/SITELONG/SITEELEV = " << *site.lat_deg << ", " << *site.lon_deg << ", "
        << site.height_m.value_or(0.0) << " (lat/lon deg, height m; they differ by " << dlat_arcsec
        << "\", " << dlon_arcsec << "\", " << dh_m << " m)";
      throw InputError(m.str());
    }
  }
  if (sites[0]) {
    k.site = sites[0];
    k.site_source = geo.names;
  } else if (sites[1]) {
    k.site = sites[1];
    k.site_source = site.names;
  }

  k.pressure_hpa = number_keyword(image, file, "PRESSURE");
  k.temperature_c = number_keyword(image, file, "TEMPERAT");
  k.relative_humidity = number_keyword(image, file, "RELHUM");
  if (k.relative_humidity && !(*k.relative_humidity >= 0.0 && *k.relative_humidity <= 1.0)) {
    malformed(file, "RELHUM", find_card(image, "RELHUM")->value,
              "relative humidity must be a fraction in [0, 1] (HUMIDITY takes percent)");
  }
  if (const auto percent = number_keyword(image, file, "HUMIDITY")) {
    if (!(*percent >= 0.0 && *percent <= 100.0)) {
      malformed(file, "HUMIDITY", find_card(image, "HUMIDITY")->value,
                "relative humidity in percent must lie in [0, 100]");
    }
    if (!k.relative_humidity) k.relative_humidity = *percent / 100.0;
  }
  k.wavelength_um = number_keyword(image, file, "WAVELENG");
  {
    const auto yaw = number_keyword(image, file, "BASEYAW");
    const auto pitch = number_keyword(image, file, "BASEPIT");
    const auto roll = number_keyword(image, file, "BASEROL");
    const int given = (yaw ? 1 : 0) + (pitch ? 1 : 0) + (roll ? 1 : 0);
    if (given != 0 && given != 3) {
      throw InputError(file +
                       ": keywords BASEYAW, BASEPIT and BASEROL (the base's attitude) come "
                       "together: only " +
                       std::to_string(given) + " of the three given");
    }
    if (given == 3) {
      if (!(*pitch >= -90.0 && *pitch <= 90.0)) {
        malformed(file, "BASEPIT", find_card(image, "BASEPIT")->value,
                  "base pitch must lie in [-90, 90] deg");
      }
      k.base_angles = frames::BaseAngles{deg_to_rad(*yaw), deg_to_rad(*pitch), deg_to_rad(*roll)};
    }
  }
  const struct {
    const char* key;
    const std::optional<double>* value;
    double lo, hi;
    const char* what;
  } ranges[] = {{"PRESSURE", &k.pressure_hpa, 0.0, 1200.0, "hPa"},
                {"TEMPERAT", &k.temperature_c, -90.0, 60.0, "deg C"},
                {"WAVELENG", &k.wavelength_um, 0.3, 30.0, "um"}};
  for (const auto& r : ranges) {
    if (*r.value && !(**r.value >= r.lo && **r.value <= r.hi)) {
      std::ostringstream problem;
      problem << "must lie in [" << r.lo << ", " << r.hi << "] " << r.what;
      malformed(file, r.key, find_card(image, r.key)->value, problem.str());
    }
  }
  return k;
}

Observation resolve_observation(const ObservationKeywords& keywords,
                                const ObservationOverrides& overrides, const std::string& file) {
  Observation o;
  if (overrides.dut1_s) {
    o.dut1_s = *overrides.dut1_s;
    o.dut1_source = "--dut1";
  } else if (keywords.dut1_s) {
    o.dut1_s = *keywords.dut1_s;
    o.dut1_source = file + " keyword DUT1";
  } else {
    o.dut1_source = "default 0";
  }
  const std::optional<astro::TwoPartJd> utc =
      overrides.utc_mid ? overrides.utc_mid : keywords.utc_mid;
  o.time_source = overrides.utc_mid  ? std::string("--time")
                  : keywords.utc_mid ? file + " keyword " + keywords.time_source
                                     : std::string();
  if (utc) o.time = astro::time_scales_from_utc(*utc, o.dut1_s, o.dut1_source);
  o.site = overrides.site ? overrides.site : keywords.site;
  o.site_source = overrides.site  ? std::string("--site-lon/--site-lat/--site-height")
                  : keywords.site ? file + " keywords " + keywords.site_source
                                  : std::string();

  std::vector<std::string> sources;
  const auto pick = [&](const std::optional<double>& given, const char* option,
                        const std::optional<double>& keyword, const char* key, double& out) {
    if (given) {
      out = *given;
      sources.push_back(option);
    } else if (keyword) {
      out = *keyword;
      sources.push_back(key);
    }
  };
  pick(overrides.pressure_hpa, "--pressure", keywords.pressure_hpa, "PRESSURE",
       o.weather.pressure_hpa);
  pick(overrides.temperature_c, "--temperature", keywords.temperature_c, "TEMPERAT",
       o.weather.temperature_c);
  pick(overrides.relative_humidity, "--humidity", keywords.relative_humidity, "RELHUM/HUMIDITY",
       o.weather.relative_humidity);
  pick(overrides.wavelength_um, "--wavelength", keywords.wavelength_um, "WAVELENG",
       o.weather.wavelength_um);
  o.pressure_known = overrides.pressure_hpa.has_value() || keywords.pressure_hpa.has_value();
  for (const std::string& s : sources) {
    o.weather_source += (o.weather_source.empty() ? "" : ", ") + s;
  }
  astro::validate_weather(
      o.weather, file + " weather (" +
                     (o.weather_source.empty() ? std::string("defaults") : o.weather_source) + ")");
  return o;
}

}  // namespace startrack::adapters
