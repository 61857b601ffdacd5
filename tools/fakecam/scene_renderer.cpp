#include "tools/fakecam/scene_renderer.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "adapters/fits/image_io.hpp"
#include "core/common/input_error.hpp"
#include "core/image/opencv_interop.hpp"
#include "plugins/sim/truth_lines.hpp"

namespace startrack::fakecam {
namespace {

cv::Mat scaled(const cv::Mat& image_16u, double factor) {
  cv::Mat out;
  image_16u.convertTo(out, CV_16UC1, factor);  // rounds and saturates at 0 and 65535
  return out;
}

class TestPattern final : public SceneRenderer {
 public:
  explicit TestPattern(double reference_exposure_s) : reference_s_(reference_exposure_s) {}

  RenderedScene render(const RenderRequest& r) override {
    const double factor = r.exposure_s / reference_s_ * r.gain_factor;
    if (cache_.empty() || cache_.cols != r.width || cache_.rows != r.height ||
        cache_ox_ != r.offset_x || cache_oy_ != r.offset_y || cache_factor_ != factor) {
      cv::Mat base(r.height, r.width, CV_16UC1);
      for (int y = 0; y < r.height; ++y) {
        auto* row = base.ptr<std::uint16_t>(y);
        for (int x = 0; x < r.width; ++x)
          row[x] = test_pattern_value(x + r.offset_x, y + r.offset_y);
      }
      cache_ = scaled(base, factor);
      cache_ox_ = r.offset_x;
      cache_oy_ = r.offset_y;
      cache_factor_ = factor;
    }
    RenderedScene scene;
    scene.full_scale = cache_.clone();
    // The frame id in the top 4 bits of the first 4 pixels (survives Mono8's 8-bit cut).
    for (int i = 0; i < 4 && i < r.width; ++i) {
      const unsigned nibble = (static_cast<unsigned>(r.frame_id) >> (4 * i)) & 0xFu;
      scene.full_scale.at<std::uint16_t>(0, i) = static_cast<std::uint16_t>(nibble << 12);
    }
    scene.cacheable = true;
    return scene;
  }
  std::string describe() const override { return "test pattern"; }

 private:
  double reference_s_;
  cv::Mat cache_;
  int cache_ox_ = 0, cache_oy_ = 0;
  double cache_factor_ = 0.0;
};

class FolderRenderer final : public SceneRenderer {
 public:
  FolderRenderer(const std::filesystem::path& folder, double reference_exposure_s)
      : folder_(folder), reference_s_(reference_exposure_s) {
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
      const auto ext = entry.path().extension().string();
      if (ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".pgm") {
        files_.push_back(entry.path());
      }
    }
    if (error) throw InputError("--frames-from " + folder.string() + ": " + error.message());
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) {
      throw InputError("--frames-from " + folder.string() +
                       ": no .png, .tif or .pgm image in the folder");
    }
  }

  RenderedScene render(const RenderRequest& r) override {
    const auto& file = files_[r.frame_index % files_.size()];
    cv::Mat image;
    try {
      image = image::as_mat(adapters::read_image(file).pixels).clone();
    } catch (const InputError&) {
      // An unreadable file streams as a black frame, as before.
    }
    if (image.type() == CV_32FC1) image.convertTo(image, CV_16UC1);  // float TIFF: saturated
    RenderedScene scene;
    if (image.empty()) {
      scene.full_scale = cv::Mat::zeros(r.height, r.width, CV_16UC1);
    } else {
      if (image.type() == CV_8UC1) image.convertTo(image, CV_16UC1, 256.0);
      cv::Mat window = cv::Mat::zeros(r.height, r.width, CV_16UC1);
      const cv::Rect wanted(r.offset_x, r.offset_y, r.width, r.height);
      const cv::Rect have = wanted & cv::Rect(0, 0, image.cols, image.rows);
      if (have.area() > 0) {
        image(have).copyTo(
            window(cv::Rect(have.x - r.offset_x, have.y - r.offset_y, have.width, have.height)));
      }
      scene.full_scale = scaled(window, r.exposure_s / reference_s_ * r.gain_factor);
    }
    scene.truth["file"] = file.filename().string();
    return scene;
  }
  std::string describe() const override {
    return std::to_string(files_.size()) + " images from " + folder_.string();
  }

 private:
  std::filesystem::path folder_;
  double reference_s_;
  std::vector<std::filesystem::path> files_;
};

class SkyRenderer final : public SceneRenderer {
 public:
  SkyRenderer(std::shared_ptr<const sim::SkySequence> sky, std::int64_t utc_offset_ns)
      : sky_(std::move(sky)), offset_ns_(utc_offset_ns) {}

  RenderedScene render(const RenderRequest& r) override {
    const auto frame = sky_->render(r.frame_index, r.utc_mid_exposure_ns + offset_ns_, r.exposure_s,
                                    r.gain_factor);
    RenderedScene scene;
    cv::Mat full = image::as_mat(frame.pixels);
    if (full.type() == CV_8UC1) {
      full.convertTo(full, CV_16UC1, 256.0);
    } else if (frame.bit_depth < 16) {
      full.convertTo(full, CV_16UC1, std::ldexp(1.0, 16 - frame.bit_depth));
    }
    const cv::Rect wanted(r.offset_x, r.offset_y, r.width, r.height);
    const cv::Rect have = wanted & cv::Rect(0, 0, full.cols, full.rows);
    scene.full_scale = cv::Mat::zeros(r.height, r.width, CV_16UC1);
    if (have.area() > 0) {
      full(have).copyTo(scene.full_scale(
          cv::Rect(have.x - r.offset_x, have.y - r.offset_y, have.width, have.height)));
    }
    // source_sequence: what the aravis source numbers this frame in a fresh session.
    scene.truth = plugins::truth_line(frame, r.frame_index + 1);
    return scene;
  }
  std::string describe() const override { return "sky of sensor " + sky_->sensor().name; }

 private:
  std::shared_ptr<const sim::SkySequence> sky_;
  std::int64_t offset_ns_;
};

}  // namespace

std::uint16_t test_pattern_value(int sensor_x, int sensor_y) {
  // A texture that differs in every bit and every byte from pixel to pixel, under a few
  // round "stars" on a 128-pixel grid.
  const auto ux = static_cast<unsigned>(sensor_x), uy = static_cast<unsigned>(sensor_y);
  unsigned value = 2000u + ((ux * 37u + uy * 101u + ux * uy * 7u) & 0x7FFu) * 4u;
  const int dx = sensor_x % 128 - 64, dy = sensor_y % 128 - 64;
  const int r2 = dx * dx + dy * dy;
  if (r2 < 64) value += static_cast<unsigned>(40000.0 * std::exp(-r2 / 8.0));
  return static_cast<std::uint16_t>(std::min(value, 65535u));
}

std::unique_ptr<SceneRenderer> make_test_pattern(double reference_exposure_s) {
  return std::make_unique<TestPattern>(reference_exposure_s);
}
std::unique_ptr<SceneRenderer> make_folder_renderer(const std::filesystem::path& folder,
                                                    double reference_exposure_s) {
  return std::make_unique<FolderRenderer>(folder, reference_exposure_s);
}
std::unique_ptr<SceneRenderer> make_sky_renderer(std::shared_ptr<const sim::SkySequence> sky,
                                                 std::int64_t utc_offset_ns) {
  return std::make_unique<SkyRenderer>(std::move(sky), utc_offset_ns);
}

}  // namespace startrack::fakecam
