// adapters/fits/wcs_file: the header is valid FITS (whole 2880-byte records of 80-character
// printable cards) and cfitsio reads back exactly the WCS that was written.
#include <fitsio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>

#include "adapters/fits/wcs_file.hpp"
#include "core/calib/sensor_model.hpp"
#include "core/common/units.hpp"
#include "core/solve/sip_wcs.hpp"

namespace startrack {
namespace {

namespace fs = std::filesystem;

solve::TanSipWcs distorted_wcs() {
  const calib::NominalGeometry g{1280, 960, 3000.0};
  const calib::SensorModel model(
      calib::SensorModelType::kPhysical, g,
      {3001.0, 3002.0, 641.0, 478.0, -0.2, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, 0.01}, "test");
  return solve::fit_tan_sip(
      model, Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix());
}

TEST(WcsFile, WholeRecordsOfPrintableCards) {
  const solve::TanSipWcs w = distorted_wcs();
  ASSERT_TRUE(w.is_sip());
  const std::string text =
      adapters::wcs_header_text(w, {"dir/caf\xc3\xa9 image with a very long name that goes on "
                                    "and on past the end of one comment card.fits",
                                    "physical"});
  ASSERT_EQ(text.size() % 2880, 0u);
  bool end = false;
  for (std::size_t i = 0; i < text.size(); i += 80) {
    const std::string card = text.substr(i, 80);
    for (char c : card) ASSERT_TRUE(c >= 32 && c <= 126) << "card " << i / 80 << ": " << card;
    if (card.rfind("END ", 0) == 0) end = true;
    if (end) continue;
    // A value card has '= ' in columns 9-10; a commentary card has none.
    const bool commentary = card.rfind("COMMENT ", 0) == 0;
    EXPECT_TRUE(commentary || card.substr(8, 2) == "= ") << card;
  }
  EXPECT_TRUE(end);
}

TEST(WcsFile, CfitsioReadsWhatWasWritten) {
  const solve::TanSipWcs w = distorted_wcs();
  ASSERT_GE(w.sip_order, 3);  // A_2_1, B_0_3 below exist
  ASSERT_GE(w.inverse_order, 1);
  const fs::path path = fs::temp_directory_path() / ("wcs-file-test-" + std::to_string(getpid()));
  adapters::write_wcs_file(path, w, {"image.fits", "physical"});
  fitsfile* f = nullptr;
  int status = 0;
  fits_open_file(&f, path.c_str(), READONLY, &status);
  ASSERT_EQ(status, 0);
  char ctype[FLEN_VALUE];
  fits_read_key(f, TSTRING, "CTYPE1", ctype, nullptr, &status);
  EXPECT_EQ(std::string(ctype), "RA---TAN-SIP");
  fits_read_key(f, TSTRING, "CTYPE2", ctype, nullptr, &status);
  EXPECT_EQ(std::string(ctype), "DEC--TAN-SIP");
  auto real = [&](const char* key) {
    double v = NAN;
    fits_read_key(f, TDOUBLE, key, &v, nullptr, &status);
    EXPECT_EQ(status, 0) << key;
    return v;
  };
  EXPECT_DOUBLE_EQ(real("CRPIX1"), 640.5);
  EXPECT_DOUBLE_EQ(real("CRPIX2"), 480.5);
  // 17 significant digits where they fit the 20 columns (CRVAL, CRPIX): exact.
  EXPECT_DOUBLE_EQ(real("CRVAL1"), w.crval1_deg);
  EXPECT_DOUBLE_EQ(real("CRVAL2"), w.crval2_deg);
  // 14 significant digits for small numbers in E notation.
  EXPECT_NEAR(real("CD1_2"), w.cd_deg_per_px(0, 1), 1e-14 * std::fabs(w.cd_deg_per_px(0, 1)));
  EXPECT_EQ(static_cast<int>(real("A_ORDER")), w.sip_order);
  EXPECT_EQ(static_cast<int>(real("BP_ORDER")), w.inverse_order);
  EXPECT_NEAR(real("A_2_1"), w.a(2, 1), 1e-13 * std::fabs(w.a(2, 1)));
  EXPECT_NEAR(real("B_0_3"), w.b(0, 3), 1e-13 * std::fabs(w.b(0, 3)));
  EXPECT_NEAR(real("AP_1_0"), w.ap(1, 0), 1e-13 * std::fabs(w.ap(1, 0)) + 1e-300);
  EXPECT_EQ(static_cast<int>(real("IMAGEW")), 1280);
  EXPECT_EQ(static_cast<int>(real("NAXIS")), 0);
  fits_close_file(f, &status);
  EXPECT_EQ(status, 0);
  fs::remove(path);
}

}  // namespace
}  // namespace startrack
