// Tests of the image readers and writers (adapters/fits).
#include "adapters/fits/image_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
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
