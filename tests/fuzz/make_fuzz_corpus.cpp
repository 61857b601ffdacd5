// Writes the seed corpus of fuzz_image_readers: small valid FITS (8, 16-bit, float with NaN)
// and PNG frames with a star, so the fuzzer starts from inputs that reach deep into the
// readers and the extractor.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <vector>

#include "adapters/fits/image_io.hpp"
#include "core/image/opencv_interop.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  cv::Mat frame(24, 20, CV_16UC1);
  for (int y = 0; y < frame.rows; ++y) {
    for (int x = 0; x < frame.cols; ++x) {
      const double r2 = (x - 9.3) * (x - 9.3) + (y - 12.6) * (y - 12.6);
      frame.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(100 + (x * 7 + y * 3) % 5 + 3000.0 * std::exp(-0.5 * r2));
    }
  }
  const std::vector<startrack::adapters::FitsKeyword> keys{{"EXPTIME", 0.1, "s"}};
  startrack::adapters::write_fits(dir / "u16.fits", startrack::image::view_of(frame), keys);
  cv::Mat byte_frame, float_frame;
  frame.convertTo(byte_frame, CV_8U, 1.0 / 16.0);
  frame.convertTo(float_frame, CV_32F);
  float_frame.at<float>(2, 3) = std::numeric_limits<float>::quiet_NaN();
  startrack::adapters::write_fits(dir / "u8.fits", startrack::image::view_of(byte_frame));
  startrack::adapters::write_fits(dir / "f32.fits", startrack::image::view_of(float_frame));
  startrack::adapters::write_png(dir / "u16.png", startrack::image::view_of(frame));
  startrack::adapters::write_png(dir / "u8.png", startrack::image::view_of(byte_frame));
  return 0;
}
