// Tests of the image readers and writers (adapters/fits).
#include "adapters/fits/image_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/common/input_error.hpp"
#include "core/image/extract.hpp"
#include "core/image/opencv_interop.hpp"

#include <opencv2/imgcodecs.hpp>

namespace startrack::adapters {
namespace {

namespace fs = std::filesystem;

fs::path temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "startrack_image_io_test";
  fs::create_directories(dir);
  return dir / name;
}

std::vector<char> file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

cv::Mat ramp(int type) {
  cv::Mat m(37, 53, type);  // odd sizes: rows and columns must not be swapped
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      const int v = (x * 7 + y * 131) % 256;
      if (type == CV_8UC1) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v);
      if (type == CV_16UC1) m.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(v * 250);
      if (type == CV_32FC1) m.at<float>(y, x) = static_cast<float>(v) * 0.5f - 3.0f;
    }
  }
  return m;
}

TEST(ImageIo, FitsRoundTripKeepsPixelsRowOrderAndKeywords) {
  for (int type : {CV_8UC1, CV_16UC1, CV_32FC1}) {
    const cv::Mat image = ramp(type);
    const fs::path path = temp_path("roundtrip.fits");
    const std::vector<FitsKeyword> keys{{"EXPTIME", 0.25, "exposure, s"},
                                        {"DATE-OBS", std::string("2026-12-13T11:00:00.000"), "UTC"},
                                        {"NSTARS", 42LL, ""},
                                        {"SIMUL", true, ""}};
    write_fits(path, startrack::image::view_of(image), keys);
    const LoadedImage loaded = read_image(path);
    EXPECT_EQ(loaded.format, "fits");
    ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), type);
    ASSERT_EQ(startrack::image::to_mat(loaded.pixels).size(), image.size());
    EXPECT_EQ(cv::norm(startrack::image::to_mat(loaded.pixels), image, cv::NORM_INF), 0.0);
    EXPECT_EQ(loaded.card("DATE-OBS"), "2026-12-13T11:00:00.000");
    EXPECT_DOUBLE_EQ(std::stod(loaded.card("EXPTIME")), 0.25);
    EXPECT_EQ(loaded.card("NSTARS"), "42");
    EXPECT_EQ(loaded.card("SIMUL"), "T");
  }
}

TEST(ImageIo, FloatFitsKeepsNan) {
  cv::Mat image = ramp(CV_32FC1);
  image.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  const fs::path path = temp_path("nan.fits");
  write_fits(path, startrack::image::view_of(image));
  const LoadedImage loaded = read_image(path);
  EXPECT_TRUE(std::isnan(loaded.pixels.at<float>(3, 4)));
  EXPECT_FLOAT_EQ(loaded.pixels.at<float>(3, 5), image.at<float>(3, 5));
  // And the extractor copes with it.
  EXPECT_NO_THROW(image::extract_stars(image::view_of(loaded.pixels)));
}

TEST(ImageIo, TruncatedAndGarbageFilesAreClearErrors) {
  const fs::path good = temp_path("good.fits");
  write_fits(good, startrack::image::view_of(ramp(CV_16UC1)));
  std::vector<char> bytes = file_bytes(good);
  ASSERT_GT(bytes.size(), 2880u * 2);
  for (std::size_t keep : {std::size_t{100}, std::size_t{2880}, bytes.size() - 2000}) {
    const fs::path cut = temp_path("truncated.fits");
    write_bytes(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(keep)));
    try {
      read_image(cut);
      FAIL() << "truncated to " << keep << " bytes was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("truncated.fits"), std::string::npos) << e.what();
    }
  }
  const fs::path garbage = temp_path("garbage.png");
  write_bytes(garbage, std::vector<char>(1000, 'x'));
  EXPECT_THROW(read_image(garbage), InputError);
  const fs::path empty = temp_path("empty.fits");
  write_bytes(empty, {});
  EXPECT_THROW(read_image(empty), InputError);
  EXPECT_THROW(read_image(temp_path("does-not-exist.fits")), InputError);
}

TEST(ImageIo, FitsWithoutPixelsIsRejected) {
  // A valid header declaring NAXIS = 0 (a header-only primary HDU).
  std::string header;
  auto card = [&](const std::string& text) {
    std::string c = text;
    c.resize(80, ' ');
    header += c;
  };
  card("SIMPLE  =                    T");
  card("BITPIX  =                   16");
  card("NAXIS   =                    0");
  card("END");
  header.resize(2880, ' ');
  const fs::path path = temp_path("naxis0.fits");
  write_bytes(path, std::vector<char>(header.begin(), header.end()));
  EXPECT_THROW(read_image(path), InputError);
}

// A FITS file written by hand (FITS Standard 4.0: 80-character cards in 2880-byte blocks,
// big-endian data), so the reader is checked against the format rather than against cfitsio.
std::vector<std::byte> hand_made_fits(const std::vector<std::string>& cards,
                                      const std::vector<unsigned char>& data) {
  std::string header;
  for (const std::string& c : cards) header += (c + std::string(80, ' ')).substr(0, 80);
  header += (std::string("END") + std::string(80, ' ')).substr(0, 80);
  header.resize((header.size() + 2879) / 2880 * 2880, ' ');
  std::vector<std::byte> out;
  for (char c : header) out.push_back(static_cast<std::byte>(c));
  for (unsigned char b : data) out.push_back(static_cast<std::byte>(b));
  out.resize((out.size() + 2879) / 2880 * 2880, std::byte{0});
  return out;
}

TEST(ImageIo, FitsReaderAppliesScalingAndKeepsCards) {
  // BITPIX 16 with BZERO 100, BSCALE 0.5 -> float; values -2, -1, 0, 1, 2, 300 (3 x 2).
  const auto scaled = hand_made_fits(
      {"SIMPLE  =                    T", "BITPIX  =                   16",
       "NAXIS   =                    2", "NAXIS1  =                    3",
       "NAXIS2  =                    2", "BZERO   =              1.0D+02 / D exponent",
       "BSCALE  =                  0.5", "OBJECT  = 'it''s M42 '         / quoted",
       "COMMENT a comment card"},
      {0xFF, 0xFE, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x01, 0x00, 0x02, 0x01, 0x2C});
  const LoadedImage loaded = read_image_from_memory(scaled, "scaled.fits");
  ASSERT_EQ(loaded.pixels.type(), startrack::image::PixelType::kF32);
  EXPECT_EQ(loaded.bit_depth, 32);
  ASSERT_EQ(loaded.pixels.width_px(), 3);
  ASSERT_EQ(loaded.pixels.height_px(), 2);
  const float expected[2][3] = {{99.0f, 99.5f, 100.0f}, {100.5f, 101.0f, 250.0f}};
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) EXPECT_EQ(loaded.pixels.at<float>(y, x), expected[y][x]);
  }
  EXPECT_EQ(loaded.card("OBJECT"), "it's M42");
  EXPECT_EQ(loaded.card("BZERO"), "1.0D+02");
  // BITPIX -64, unscaled: doubles narrowed to float, NaN kept.
  const auto doubles =
      hand_made_fits({"SIMPLE  =                    T", "BITPIX  =                  -64",
                      "NAXIS   =                    2", "NAXIS1  =                    2",
                      "NAXIS2  =                    1"},
                     {0x3F, 0xF8, 0, 0, 0, 0, 0, 0, 0x7F, 0xF8, 0, 0, 0, 0, 0, 0});
  const LoadedImage d = read_image_from_memory(doubles, "doubles.fits");
  EXPECT_EQ(d.pixels.at<float>(0, 0), 1.5f);
  EXPECT_TRUE(std::isnan(d.pixels.at<float>(0, 1)));
  // Unsigned 8-bit: read as is.
  const auto bytes =
      hand_made_fits({"SIMPLE  =                    T", "BITPIX  =                    8",
                      "NAXIS   =                    2", "NAXIS1  =                    2",
                      "NAXIS2  =                    1"},
                     {7, 250});
  const LoadedImage b = read_image_from_memory(bytes, "bytes.fits");
  ASSERT_EQ(b.pixels.type(), startrack::image::PixelType::kU8);
  EXPECT_EQ(b.pixels.at<std::uint8_t>(0, 1), 250);
  // No END card, a non-numeric BITPIX, a missing NAXIS2: errors naming the file.
  auto header_only = scaled;
  std::fill(header_only.begin(), header_only.end(), std::byte{' '});
  std::copy_n(scaled.begin(), 80, header_only.begin());
  const auto bad_bitpix =
      hand_made_fits({"SIMPLE  =                    T", "BITPIX  =                 'ab'",
                      "NAXIS   =                    2", "NAXIS1  =                    2",
                      "NAXIS2  =                    1"},
                     {0, 0});
  const auto no_naxis2 =
      hand_made_fits({"SIMPLE  =                    T", "BITPIX  =                    8",
                      "NAXIS   =                    2", "NAXIS1  =                    2"},
                     {0, 0});
  for (const auto& [bytes_of, what] :
       {std::pair{header_only, "no END"}, {bad_bitpix, "BITPIX"}, {no_naxis2, "NAXIS2"}}) {
    try {
      (void)read_image_from_memory(bytes_of, "bad.fits");
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.fits"), std::string::npos) << e.what();
    }
  }
}

TEST(ImageIo, PngRoundTrip16Bit) {
  const cv::Mat image = ramp(CV_16UC1);
  const fs::path path = temp_path("frame.png");
  write_png(path, startrack::image::view_of(image));
  const LoadedImage loaded = read_image(path);
  EXPECT_EQ(loaded.format, "png");
  EXPECT_EQ(loaded.bit_depth, 16);
  EXPECT_EQ(cv::norm(startrack::image::to_mat(loaded.pixels), image, cv::NORM_INF), 0.0);
  EXPECT_THROW(write_png(temp_path("bad.png"), startrack::image::view_of(cv::Mat(4, 4, CV_32FC1))),
               InputError);
}

// TIFF (libtiff) and JPEG (libjpeg-turbo); a colour JPEG becomes grey. The codecs in detail:
// raster_codecs_test.cpp.
TEST(ImageIo, TiffAndJpegAreRead) {
  const cv::Mat image = ramp(CV_16UC1);
  const fs::path tiff = temp_path("frame.tif");
  ASSERT_TRUE(cv::imwrite(tiff.string(), image));
  const LoadedImage t = read_image(tiff);
  EXPECT_EQ(t.format, "tiff");
  EXPECT_EQ(cv::norm(startrack::image::to_mat(t.pixels), image, cv::NORM_INF), 0.0);
  cv::Mat colour(40, 30, CV_8UC3, cv::Scalar(10, 120, 200));
  const fs::path jpeg = temp_path("frame.jpg");
  ASSERT_TRUE(cv::imwrite(jpeg.string(), colour));
  const LoadedImage j = read_image(jpeg);
  EXPECT_EQ(j.format, "jpeg");
  EXPECT_EQ(startrack::image::to_mat(j.pixels).type(), CV_8UC1);
  EXPECT_EQ(startrack::image::to_mat(j.pixels).size(), colour.size());
}

}  // namespace
}  // namespace startrack::adapters
