#include "adapters/fits/wcs_file.hpp"

#include <cstdio>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include "core/common/input_error.hpp"

namespace startrack::adapters {

namespace {

class Cards {
 public:
  // Fixed format: value right-justified in columns 11-30 (strings left-justified from 11).
  void value(const std::string& key, const std::string& v, const std::string& comment) {
    char line[96];
    const bool is_string = !v.empty() && v.front() == '\'';
    std::snprintf(line, sizeof line, is_string ? "%-8.8s= %-20s" : "%-8.8s= %20s", key.c_str(),
                  v.c_str());
    add(comment.empty() ? std::string(line) : std::string(line) + " / " + comment);
  }
  void real(const std::string& key, double v, const std::string& comment) {
    value(key, number(v), comment);
  }
  void integer(const std::string& key, long v, const std::string& comment) {
    value(key, std::to_string(v), comment);
  }
  void text(const std::string& key, const std::string& s) {
    // One idea per COMMENT card, wrapped at word boundaries into 72 columns.
    std::string rest;
    for (char c : s) {
      if (c >= 32 && c <= 126) rest += c;  // FITS headers are printable ASCII
    }
    while (!rest.empty()) {
      std::size_t n = rest.size();
      if (n > 72) {
        n = rest.rfind(' ', 72);
        if (n == std::string::npos || n == 0) n = 72;
      }
      add(key + std::string(8 - key.size(), ' ') + rest.substr(0, n));
      rest = n < rest.size() ? rest.substr(rest[n] == ' ' ? n + 1 : n) : std::string();
    }
  }
  std::string finish() {
    add("END");
    std::string out = text_;
    out.append((2880 - out.size() % 2880) % 2880, ' ');
    return out;
  }

  static std::string quoted(const std::string& s) {
    std::string v = "'";
    for (char c : s) {
      if (c < 32 || c > 126) continue;  // FITS strings are printable ASCII
      v += c;
      if (c == '\'') v += '\'';
    }
    if (v.size() > 68) v.resize(68);
    while (v.size() < 9) v += ' ';  // at least 8 characters between the quotes
    return v + "'";
  }

 private:
  // The most significant digits (17 round-trips a double) that fit the 20 fixed-format
  // columns; 14 in E notation for the rest.
  static std::string number(double v) {
    char s[40];
    std::string t;
    for (int digits = 17; digits >= 15; --digits) {
      std::snprintf(s, sizeof s, "%.*G", digits, v);
      t = s;
      if (t.size() <= 20) break;
    }
    if (t.size() > 20) {
      std::snprintf(s, sizeof s, "%.13E", v);
      t = s;
    }
    if (t.find_first_of(".E") == std::string::npos) t += ".0";
    return t;
  }
  void add(std::string card) {
    card.resize(80, ' ');
    text_ += card;
  }
  std::string text_;
};

void polynomial_cards(Cards& cards, const char* name, const Eigen::MatrixXd& c, int lo, int order,
                      const char* meaning) {
  cards.integer(std::string(name) + "_ORDER", order, meaning);
  for (int n = lo; n <= order; ++n) {
    for (int p = n; p >= 0; --p) {
      const int q = n - p;
      cards.real(std::string(name) + "_" + std::to_string(p) + "_" + std::to_string(q), c(p, q),
                 "");
    }
  }
}

}  // namespace

std::string wcs_header_text(const solve::TanSipWcs& w, const WcsProvenance& provenance) {
  const bool sip = w.is_sip();
  Cards cards;
  cards.value("SIMPLE", "T", "header-only FITS with a celestial WCS");
  cards.integer("BITPIX", 8, "");
  cards.integer("NAXIS", 0, "no data");
  cards.integer("WCSAXES", 2, "");
  cards.value("CTYPE1", Cards::quoted(sip ? "RA---TAN-SIP" : "RA---TAN"),
              sip ? "gnomonic + SIP distortion" : "gnomonic");
  cards.value("CTYPE2", Cards::quoted(sip ? "DEC--TAN-SIP" : "DEC--TAN"),
              sip ? "gnomonic + SIP distortion" : "gnomonic");
  cards.value("CUNIT1", Cards::quoted("deg"), "");
  cards.value("CUNIT2", Cards::quoted("deg"), "");
  cards.value("RADESYS", Cards::quoted("ICRS"), "catalog positions, J2000 astrometric");
  cards.real("EQUINOX", 2000.0, "");
  cards.real("CRVAL1", w.crval1_deg, "RA of the detector centre, deg");
  cards.real("CRVAL2", w.crval2_deg, "Dec of the detector centre, deg");
  cards.real("CRPIX1", w.crpix1, "detector centre, 1-based column");
  cards.real("CRPIX2", w.crpix2, "detector centre, 1-based row");
  cards.real("CD1_1", w.cd_deg_per_px(0, 0), "deg per px");
  cards.real("CD1_2", w.cd_deg_per_px(0, 1), "deg per px");
  cards.real("CD2_1", w.cd_deg_per_px(1, 0), "deg per px");
  cards.real("CD2_2", w.cd_deg_per_px(1, 1), "deg per px");
  cards.real("LONPOLE", 180.0, "TAN default");
  cards.integer("IMAGEW", w.width_px, "image width, px");
  cards.integer("IMAGEH", w.height_px, "image height, px");
  if (sip) {
    polynomial_cards(cards, "A", w.a, 2, w.sip_order, "SIP forward, pixel x");
    polynomial_cards(cards, "B", w.b, 2, w.sip_order, "SIP forward, pixel y");
    polynomial_cards(cards, "AP", w.ap, 1, w.inverse_order, "SIP inverse, pixel x");
    polynomial_cards(cards, "BP", w.bp, 1, w.inverse_order, "SIP inverse, pixel y");
  }
  cards.text("COMMENT", "startrack solve of " + provenance.source);
  cards.text("COMMENT", "sensor model: " + provenance.sensor_model);
  cards.text("COMMENT",
             "Sky: ICRS catalog places (J2000 astrometric; aberration not removed), as plate "
             "solvers fit them; not the true (aberration-free) attitude.");
  cards.text("COMMENT",
             "Pixels: FITS (1, 1) is the centre of column 0, row 0 of the image as stored "
             "(FITS y = 1 is row 0).");
  char fit[240];
  if (w.stars_fitted > 0) {
    std::snprintf(fit, sizeof fit,
                  "SIP order %d fitted to %d matched catalog stars: rms %.3f arcsec, "
                  "cross-validated %.3f arcsec; inverse (AP/BP) max %.2e px.",
                  w.sip_order, w.stars_fitted, w.star_rms_arcsec, w.star_held_out_rms_arcsec,
                  w.inverse_max_error_px);
  } else if (sip) {
    std::snprintf(fit, sizeof fit,
                  "SIP fit vs the sensor model over the detector: max %.2e px, rms %.2e px; "
                  "inverse (AP/BP) max %.2e px.",
                  w.max_error_px, w.rms_error_px, w.inverse_max_error_px);
  } else {
    std::snprintf(fit, sizeof fit, "TAN vs the sensor model over the detector: max %.2e px.",
                  w.max_error_px);
  }
  cards.text("COMMENT", fit);
  return cards.finish();
}

void write_wcs_file(const std::filesystem::path& path, const solve::TanSipWcs& wcs,
                    const WcsProvenance& provenance) {
  const std::string text = wcs_header_text(wcs, provenance);
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw InputError("WCS file " + tmp.string() + ": cannot write");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("WCS file " + path.string() + ": cannot rename the temporary file into place");
  }
}

}  // namespace startrack::adapters
