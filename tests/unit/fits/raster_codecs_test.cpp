// Tests of the JPEG, PNG, TIFF and PGM codecs behind adapters::read_image (libjpeg-turbo,
// libpng, libtiff, by hand). OpenCV's imgcodecs is the independent reference here: it writes
// the test files and decodes them for comparison. Colour is reduced to BT.601 luma by both,
// each in its own integer arithmetic, so they may differ by one rounding step: 1 DN.
#include <tiffio.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "adapters/fits/image_io.hpp"
#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"

namespace startrack::adapters {
namespace {

namespace fs = std::filesystem;

fs::path temp_path(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "startrack_raster_codecs_test";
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

// A frame with structure at every scale (smooth gradients, sharp edges, a few point-like
// peaks), 8-bit per channel, odd sizes so that rows and columns cannot be swapped unseen.
cv::Mat colour_scene() {
  cv::Mat m(61, 83, CV_8UC3);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      auto& p = m.at<cv::Vec3b>(y, x);
      p[0] = static_cast<std::uint8_t>((x * 3 + y) % 256);                 // blue
      p[1] = static_cast<std::uint8_t>((x * y) % 251);                     // green
      p[2] = static_cast<std::uint8_t>(((x / 8 + y / 8) % 2) * 200 + 20);  // red: a checkerboard
    }
  }
  m.at<cv::Vec3b>(30, 40) = {255, 255, 255};
  m.at<cv::Vec3b>(10, 70) = {250, 240, 255};
  return m;
}

cv::Mat grey_ramp(int type) {
  cv::Mat m(37, 53, type);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      const int v = (x * 7 + y * 131) % 256;
      if (type == CV_8UC1) m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(v);
      if (type == CV_16UC1) m.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(v * 257 - y);
    }
  }
  return m;
}

double max_difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_INF);
}

void expect_input_error_naming(const fs::path& path) {
  try {
    (void)read_image(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos) << e.what();
  }
}

// Cuts the file at several points (inside the header, inside the pixel data, just before the
// end) and expects an InputError naming the file every time.
void expect_truncations_rejected(const fs::path& good, const std::string& extension) {
  const std::vector<char> bytes = file_bytes(good);
  ASSERT_GT(bytes.size(), 200u);
  for (std::size_t keep :
       {std::size_t{20}, bytes.size() / 3, bytes.size() * 2 / 3, bytes.size() - 8}) {
    const fs::path cut = temp_path("truncated" + extension);
    write_bytes(cut, std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(keep)));
    SCOPED_TRACE("kept " + std::to_string(keep) + " of " + std::to_string(bytes.size()));
    expect_input_error_naming(cut);
  }
}

TEST(RasterCodecs, Png8And16BitRoundTripExactly) {
  for (int type : {CV_8UC1, CV_16UC1}) {
    const cv::Mat image = grey_ramp(type);
    const fs::path path = temp_path("grey.png");
    write_png(path, startrack::image::view_of(image));
    const LoadedImage loaded = read_image(path);
    EXPECT_EQ(loaded.format, "png");
    EXPECT_EQ(loaded.bit_depth, type == CV_8UC1 ? 8 : 16);
    ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), type);
    EXPECT_EQ(max_difference(startrack::image::to_mat(loaded.pixels), image), 0.0);
    // And OpenCV reads our file the same.
    EXPECT_EQ(max_difference(cv::imread(path.string(), cv::IMREAD_UNCHANGED), image), 0.0);
  }
}

TEST(RasterCodecs, PngWrittenByOpenCvIncludingColourAndAlpha) {
  const cv::Mat colour = colour_scene();
  const fs::path rgb = temp_path("colour.png");
  ASSERT_TRUE(cv::imwrite(rgb.string(), colour));
  const LoadedImage loaded = read_image(rgb);
  ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), CV_8UC1);
  EXPECT_LE(max_difference(startrack::image::to_mat(loaded.pixels),
                           cv::imread(rgb.string(), cv::IMREAD_GRAYSCALE)),
            1.0);
  cv::Mat with_alpha(colour.size(), CV_8UC4);
  cv::mixChannels(std::vector<cv::Mat>{colour, cv::Mat(colour.size(), CV_8UC1, cv::Scalar(7))},
                  std::vector<cv::Mat>{with_alpha}, {0, 0, 1, 1, 2, 2, 3, 3});
  const fs::path rgba = temp_path("alpha.png");
  ASSERT_TRUE(cv::imwrite(rgba.string(), with_alpha));
  EXPECT_LE(max_difference(startrack::image::to_mat(read_image(rgba).pixels),
                           startrack::image::to_mat(loaded.pixels)),
            0.0);  // alpha ignored
}

TEST(RasterCodecs, TruncatedOrCorruptPngIsAnInputErrorNamingTheFile) {
  const fs::path good = temp_path("good.png");
  write_png(good, startrack::image::view_of(grey_ramp(CV_16UC1)));
  expect_truncations_rejected(good, ".png");
  std::vector<char> bytes = file_bytes(good);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x55);  // CRC mismatch
  const fs::path corrupt = temp_path("corrupt.png");
  write_bytes(corrupt, bytes);
  expect_input_error_naming(corrupt);
}

TEST(RasterCodecs, ColourJpegBecomesItsLumaWithinOneDnOfOpenCv) {
  const cv::Mat colour = colour_scene();
  const fs::path path = temp_path("colour.jpg");
  ASSERT_TRUE(cv::imwrite(path.string(), colour, {cv::IMWRITE_JPEG_QUALITY, 90}));
  const LoadedImage loaded = read_image(path);
  EXPECT_EQ(loaded.format, "jpeg");
  EXPECT_EQ(loaded.bit_depth, 8);
  ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), CV_8UC1);
  ASSERT_EQ(startrack::image::to_mat(loaded.pixels).size(), colour.size());
  const cv::Mat reference = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  EXPECT_LE(max_difference(startrack::image::to_mat(loaded.pixels), reference), 1.0);
  // It is the luma of the scene, not of something else (JPEG loses detail: a loose bound).
  cv::Mat luma(colour.size(), CV_8UC1);
  for (int y = 0; y < colour.rows; ++y) {
    for (int x = 0; x < colour.cols; ++x) {
      const auto& p = colour.at<cv::Vec3b>(y, x);
      luma.at<std::uint8_t>(y, x) =
          cv::saturate_cast<std::uint8_t>(0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2]);
    }
  }
  EXPECT_LT(cv::norm(startrack::image::to_mat(loaded.pixels), luma, cv::NORM_L1) /
                static_cast<double>(luma.total()),
            6.0);
}

TEST(RasterCodecs, GreyAndProgressiveJpegMatchOpenCv) {
  const cv::Mat grey = grey_ramp(CV_8UC1);
  for (bool progressive : {false, true}) {
    const fs::path path = temp_path(progressive ? "progressive.jpg" : "grey.jpg");
    ASSERT_TRUE(cv::imwrite(
        path.string(), grey,
        {cv::IMWRITE_JPEG_QUALITY, 95, cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0}));
    const LoadedImage loaded = read_image(path);
    EXPECT_EQ(max_difference(startrack::image::to_mat(loaded.pixels),
                             cv::imread(path.string(), cv::IMREAD_GRAYSCALE)),
              0.0);
  }
}

TEST(RasterCodecs, TruncatedJpegIsAnInputErrorNamingTheFile) {
  const fs::path good = temp_path("good.jpg");
  ASSERT_TRUE(cv::imwrite(good.string(), colour_scene(), {cv::IMWRITE_JPEG_QUALITY, 95}));
  expect_truncations_rejected(good, ".jpg");
}

TEST(RasterCodecs, OversizedJpegHeaderIsRefusedBeforeDecoding) {
  const fs::path good = temp_path("small.jpg");
  ASSERT_TRUE(cv::imwrite(good.string(), grey_ramp(CV_8UC1)));
  std::vector<char> bytes = file_bytes(good);
  // SOF0: FF C0, length (2), precision (1), height (2), width (2), big-endian.
  std::size_t sof = 0;
  for (std::size_t i = 2; i + 9 < bytes.size() && sof == 0; ++i) {
    if (static_cast<unsigned char>(bytes[i]) == 0xFF &&
        static_cast<unsigned char>(bytes[i + 1]) == 0xC0) {
      sof = i;
    }
  }
  ASSERT_GT(sof, 0u);
  for (std::size_t k : {std::size_t{5}, std::size_t{7}}) {  // 60000 x 60000 px
    bytes[sof + k] = static_cast<char>(0xEA);
    bytes[sof + k + 1] = static_cast<char>(0x60);
  }
  const fs::path big = temp_path("huge.jpg");
  write_bytes(big, bytes);
  try {
    (void)read_image(big);
    FAIL() << "a 60000 x 60000 JPEG was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.jpg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("64 Mpixel"), std::string::npos) << e.what();
  }
}

TEST(RasterCodecs, TiffGreyAndColourWrittenByOpenCv) {
  for (int type : {CV_8UC1, CV_16UC1}) {
    const cv::Mat image = grey_ramp(type);
    const fs::path path = temp_path("grey.tif");
    ASSERT_TRUE(cv::imwrite(path.string(), image));
    const LoadedImage loaded = read_image(path);
    EXPECT_EQ(loaded.format, "tiff");
    EXPECT_EQ(loaded.bit_depth, type == CV_8UC1 ? 8 : 16);
    ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), type);
    EXPECT_EQ(max_difference(startrack::image::to_mat(loaded.pixels), image), 0.0);
  }
  const cv::Mat colour = colour_scene();
  const fs::path path = temp_path("colour.tif");
  ASSERT_TRUE(cv::imwrite(path.string(), colour));
  const LoadedImage loaded = read_image(path);
  ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), CV_8UC1);
  EXPECT_LE(max_difference(startrack::image::to_mat(loaded.pixels),
                           cv::imread(path.string(), cv::IMREAD_GRAYSCALE)),
            1.0);
}

// Written with libtiff directly: 16-bit in 16 x 16 tiles (partial tiles at the right and
// bottom edges) and 16-bit RGB in separate planes, layouts OpenCV's writer never makes.
TEST(RasterCodecs, TiledAndPlanarTiffs) {
  const cv::Mat image = grey_ramp(CV_16UC1);
  const fs::path tiled = temp_path("tiled.tif");
  {
    TIFF* t = TIFFOpen(tiled.c_str(), "w");
    ASSERT_NE(t, nullptr);
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(image.cols));
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(image.rows));
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(t, TIFFTAG_TILEWIDTH, 16);
    TIFFSetField(t, TIFFTAG_TILELENGTH, 16);
    std::vector<std::uint16_t> tile(16 * 16);
    for (int ty = 0; ty < image.rows; ty += 16) {
      for (int tx = 0; tx < image.cols; tx += 16) {
        std::fill(tile.begin(), tile.end(), std::uint16_t{0});
        for (int y = ty; y < std::min(ty + 16, image.rows); ++y) {
          for (int x = tx; x < std::min(tx + 16, image.cols); ++x) {
            tile[static_cast<std::size_t>((y - ty) * 16 + (x - tx))] =
                image.at<std::uint16_t>(y, x);
          }
        }
        ASSERT_GT(TIFFWriteTile(t, tile.data(), static_cast<std::uint32_t>(tx),
                                static_cast<std::uint32_t>(ty), 0, 0),
                  0);
      }
    }
    TIFFClose(t);
  }
  const LoadedImage t = read_image(tiled);
  ASSERT_EQ(startrack::image::to_mat(t.pixels).type(), CV_16UC1);
  EXPECT_EQ(max_difference(startrack::image::to_mat(t.pixels), image), 0.0);

  const fs::path planar = temp_path("planar.tif");
  {
    TIFF* p = TIFFOpen(planar.c_str(), "w");
    ASSERT_NE(p, nullptr);
    TIFFSetField(p, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(image.cols));
    TIFFSetField(p, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(image.rows));
    TIFFSetField(p, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(p, TIFFTAG_SAMPLESPERPIXEL, 3);
    TIFFSetField(p, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_RGB);
    TIFFSetField(p, TIFFTAG_PLANARCONFIG, PLANARCONFIG_SEPARATE);
    TIFFSetField(p, TIFFTAG_ROWSPERSTRIP, 5);
    // Red = the ramp, green = the ramp / 2, blue = 0: grey = 0.299 R + 0.587 G.
    for (std::uint16_t plane = 0; plane < 3; ++plane) {
      for (int y = 0; y < image.rows; ++y) {
        std::vector<std::uint16_t> row(static_cast<std::size_t>(image.cols));
        for (int x = 0; x < image.cols; ++x) {
          const std::uint16_t v = image.at<std::uint16_t>(y, x);
          row[static_cast<std::size_t>(x)] = plane == 0   ? v
                                             : plane == 1 ? static_cast<std::uint16_t>(v / 2)
                                                          : 0;
        }
        ASSERT_EQ(TIFFWriteScanline(p, row.data(), static_cast<std::uint32_t>(y), plane), 1);
      }
    }
    TIFFClose(p);
  }
  const LoadedImage rgb = read_image(planar);
  ASSERT_EQ(startrack::image::to_mat(rgb.pixels).type(), CV_16UC1);
  EXPECT_EQ(rgb.bit_depth, 16);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const double v = image.at<std::uint16_t>(y, x);
      ASSERT_NEAR(rgb.pixels.at<std::uint16_t>(y, x), 0.299 * v + 0.587 * (v / 2), 1.0)
          << "at (" << x << ", " << y << ")";
    }
  }
}

TEST(RasterCodecs, TruncatedTiffIsAnInputErrorNamingTheFile) {
  const fs::path good = temp_path("good.tif");
  cv::Mat big(200, 300, CV_16UC1);
  cv::randu(big, 0, 65535);  // incompressible: the cut lands in the pixel data
  ASSERT_TRUE(cv::imwrite(good.string(), big));
  expect_truncations_rejected(good, ".tif");
}

TEST(RasterCodecs, BinaryPgm8And16Bit) {
  for (int type : {CV_8UC1, CV_16UC1}) {
    const cv::Mat image = grey_ramp(type);
    const fs::path path = temp_path("frame.pgm");
    ASSERT_TRUE(cv::imwrite(path.string(), image));
    const LoadedImage loaded = read_image(path);
    EXPECT_EQ(loaded.format, "pgm");
    ASSERT_EQ(startrack::image::to_mat(loaded.pixels).type(), type);
    EXPECT_EQ(max_difference(startrack::image::to_mat(loaded.pixels), image), 0.0);
    expect_truncations_rejected(path, ".pgm");
  }
  const fs::path huge = temp_path("huge.pgm");
  const std::string header = "P5\n# comment\n10000 10000\n255\n";
  write_bytes(huge, std::vector<char>(header.begin(), header.end()));
  try {
    (void)read_image(huge);
    FAIL() << "a 10000 x 10000 PGM header was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("64 Mpixel"), std::string::npos) << e.what();
  }
}

TEST(RasterCodecs, UnknownBytesAreAnInputErrorNamingTheFile) {
  const fs::path path = temp_path("noise.bin");
  write_bytes(path, std::vector<char>(500, 'q'));
  expect_input_error_naming(path);
}

}  // namespace
}  // namespace startrack::adapters
