#include "tools/fakecam/fake_camera.hpp"

#include <arv.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <thread>

#include "core/common/input_error.hpp"
#include "tools/fakecam/pixel_packing.hpp"

namespace startrack::fakecam {
namespace {

std::filesystem::path write_temp_xml(const std::string& xml) {
  char name[] = "/tmp/startrack-fakecam-XXXXXX.xml";
  const int fd = mkstemps(name, 4);
  if (fd < 0) throw InputError("fakecam: cannot create a temporary GenICam file in /tmp");
  std::size_t written = 0;
  while (written < xml.size()) {
    const auto n = ::write(fd, xml.data() + written, xml.size() - written);
    if (n <= 0) break;
    written += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (written != xml.size()) throw InputError(std::string("fakecam: cannot write ") + name);
  return name;
}

std::uint32_t read_register(ArvFakeCamera* camera, std::uint32_t address) {
  guint32 value = 0;
  arv_fake_camera_read_register(camera, address, &value);
  return value;
}

void check_options(const FakeCameraOptions& o) {
  if (o.sensor_width < 2 || o.sensor_height < 1 || o.sensor_width > 16384 ||
      o.sensor_height > 16384) {
    throw InputError("fakecam: sensor size " + std::to_string(o.sensor_width) + "x" +
                     std::to_string(o.sensor_height) + " (from --sensor-size) is outside 2..16384");
  }
  if (!(o.frame_rate_hz >= 0.1 && o.frame_rate_hz <= 1000.0)) {
    throw_bad_value("frame rate", o.frame_rate_hz, "--frame-rate", "Hz is outside [0.1, 1000]");
  }
  if (!(o.exposure_s >= 1e-5 && o.exposure_s <= 10.0)) {
    throw_bad_value("exposure", o.exposure_s, "--exposure", "s is outside [1e-5, 10]");
  }
  if (!(o.gain_db >= 0.0 && o.gain_db <= 24.0)) {
    throw_bad_value("gain", o.gain_db, "--gain", "dB is outside [0, 24]");
  }
  if (!(o.packet_loss_fraction >= 0.0 && o.packet_loss_fraction < 1.0)) {
    throw_bad_value("packet loss fraction", o.packet_loss_fraction, "--drop-fraction",
                    "is outside [0, 1)");
  }
  bool offered = false;
  for (const auto& f : o.genicam.pixel_formats) offered = offered || f == o.pixel_format;
  if (!offered) {
    throw InputError("fakecam: pixel format " + o.pixel_format +
                     " (from --pixel-format) is not among the offered formats (--pixel-formats)");
  }
}

}  // namespace

FakeCamera::FakeCamera(FakeCameraOptions options, std::unique_ptr<SceneRenderer> renderer)
    : options_(std::move(options)), renderer_(std::move(renderer)) {
  check_options(options_);
  const std::uint32_t format = pixel_format_code(options_.pixel_format, "--pixel-format");
  if (!options_.truth_path.empty()) {
    truth_.open(options_.truth_path,
                std::ios::out | (options_.truth_append ? std::ios::app : std::ios::trunc));
    if (!truth_) throw InputError("--truth " + options_.truth_path.string() + ": cannot write");
  }
  genicam_path_ = write_temp_xml(genicam_xml(options_.genicam));
  camera_ = arv_gv_fake_camera_new_full(options_.address.c_str(), options_.serial.c_str(),
                                        genicam_path_.c_str());
  if (camera_ == nullptr || !arv_gv_fake_camera_is_running(camera_)) {
    if (camera_ != nullptr) g_object_unref(camera_);
    std::filesystem::remove(genicam_path_);
    throw InputError("fakecam: cannot serve GigE Vision on " + options_.address +
                     " (from --address): is another camera on its GVCP port 3956?");
  }
  // Aravis read the description at construction: the file can go now (so that a killed
  // process leaves nothing behind).
  std::filesystem::remove(genicam_path_);
  if (options_.packet_loss_fraction > 0.0) {
    g_object_set(camera_, "gvsp-lost-ratio", options_.packet_loss_fraction, nullptr);
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
  const auto w = static_cast<std::uint32_t>(options_.sensor_width);
  const auto h = static_cast<std::uint32_t>(options_.sensor_height);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, w);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, h);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, w);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, h);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, format);
  arv_fake_camera_write_register(
      fake, ARV_FAKE_CAMERA_REGISTER_EXPOSURE_TIME_US,
      static_cast<std::uint32_t>(std::lround(options_.exposure_s * 1e6)));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_GAIN_RAW,
                                 static_cast<std::uint32_t>(std::lround(options_.gain_db * 100.0)));
  arv_fake_camera_write_register(
      fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
      static_cast<std::uint32_t>(std::lround(1e6 / options_.frame_rate_hz)));
  arv_fake_camera_set_fill_pattern(fake, &FakeCamera::fill, this);
}

FakeCamera::~FakeCamera() {
  g_object_unref(camera_);  // joins Aravis' threads: no callback after this
  std::error_code ignored;
  std::filesystem::remove(genicam_path_, ignored);
}

std::uint64_t FakeCamera::frames_produced() const {
  std::lock_guard lock(mutex_);
  return frames_produced_;
}

void FakeCamera::stop_acquisition() {
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION, 0);
  // The GVSP thread finishes the frame it is sending (at most one frame period).
  std::this_thread::sleep_for(std::chrono::duration<double>(2.0 / options_.frame_rate_hz + 0.05));
}

std::optional<SentFrame> FakeCamera::sent_frame(std::uint64_t frame_index) const {
  std::lock_guard lock(mutex_);
  const auto it = history_.find(frame_index);
  if (it == history_.end()) return std::nullopt;
  SentFrame copy = it->second;
  copy.values = it->second.values.clone();
  return copy;
}

std::string FakeCamera::describe() const {
  std::ostringstream text;
  text << "GigE Vision fake camera " << options_.serial << " on " << options_.address << ", sensor "
       << options_.sensor_width << "x" << options_.sensor_height << ", " << renderer_->describe();
  return text.str();
}

void FakeCamera::fill(ArvBuffer* buffer, void* self, std::uint32_t exposure_us, std::uint32_t gain,
                      std::uint32_t pixel_format) {
  static_cast<FakeCamera*>(self)->fill_frame(buffer, exposure_us, gain, pixel_format);
}

void FakeCamera::fill_frame(ArvBuffer* buffer, std::uint32_t exposure_us,
                            std::uint32_t gain_centi_db, std::uint32_t pixel_format) {
  const auto now = std::chrono::system_clock::now();
  const auto fill_start = std::chrono::steady_clock::now();
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(camera_);
  RenderRequest request;
  request.width = static_cast<int>(read_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH));
  request.height = static_cast<int>(read_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT));
  request.offset_x = static_cast<int>(read_register(fake, ARV_FAKE_CAMERA_REGISTER_X_OFFSET));
  request.offset_y = static_cast<int>(read_register(fake, ARV_FAKE_CAMERA_REGISTER_Y_OFFSET));
  request.exposure_s = exposure_us * 1e-6;
  const double gain_db = gain_centi_db / 100.0;
  request.gain_factor = std::pow(10.0, gain_db / 20.0);
  // The exposure "ends" when the frame goes on the wire, i.e. after rendering: the render
  // time is predicted from the previous frames, so the truth time is what a host sees
  // (minus the transfer), not the time rendering began.
  const std::int64_t predicted_ns = render_estimate_ns_;
  request.utc_mid_exposure_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count() +
      predicted_ns - static_cast<std::int64_t>(exposure_us) * 500;
  if (significant_bits(pixel_format) == 0 || request.width <= 0 || request.height <= 0) return;
  // Aravis reports size 0 for a buffer inside the fill callback (platform notes): the data
  // pointer is valid and the buffer was sized from the same registers.
  auto* data = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  if (data == nullptr) return;

  std::uint64_t index = 0;
  {
    std::lock_guard lock(mutex_);
    index = frames_produced_++;
  }
  request.frame_index = index;
  // The GVSP block id of this frame, set before the callback (Aravis' fake camera starts
  // numbering at 65401, so the 16-bit wrap 65535 -> 1 comes after 135 frames).
  request.frame_id = static_cast<std::uint16_t>(arv_buffer_get_frame_id(buffer));
  RenderedScene scene = renderer_->render(request);
  const cv::Mat values = to_format_values(scene.full_scale, pixel_format);
  if (pixel_format == ARV_PIXEL_FORMAT_MONO_8 || pixel_format == ARV_PIXEL_FORMAT_MONO_16 ||
      pixel_format == ARV_PIXEL_FORMAT_MONO_12 || values.cols % 2 == 0) {
    pack(values, pixel_format, data);
  }
  // Rendering + packing: the frame leaves now.
  const auto render_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::steady_clock::now() - fill_start)
                             .count();
  render_estimate_ns_ =
      render_estimate_ns_ == 0 ? render_ns : (render_estimate_ns_ * 3 + render_ns) / 4;

  std::lock_guard lock(mutex_);
  if (options_.history_frames > 0) {
    SentFrame sent{index, request.frame_id, pixel_format, values, request.exposure_s, gain_db};
    history_[index] = std::move(sent);
    while (history_.size() > static_cast<std::size_t>(options_.history_frames)) {
      history_.erase(history_.begin());  // the oldest
    }
  }
  if (truth_.is_open()) {
    nlohmann::json line = {{"frame_id", request.frame_id},
                           {"frame_index", index},
                           {"source_sequence", index + 1},
                           {"utc_posix_ns", request.utc_mid_exposure_ns},
                           {"exposure_s", request.exposure_s},
                           {"gain_db", gain_db},
                           {"gain_factor", request.gain_factor},
                           {"pixel_format", pixel_format_name(pixel_format)},
                           {"width", request.width},
                           {"height", request.height},
                           {"offset_x", request.offset_x},
                           {"offset_y", request.offset_y}};
    line.update(scene.truth);
    // How long rendering took, and how far off its prediction was (the truth time's error
    // against a host clock that sees the frame leave now).
    line["render_s"] = static_cast<double>(render_ns) * 1e-9;
    line["render_prediction_error_s"] = static_cast<double>(render_ns - predicted_ns) * 1e-9;
    line["frame_id"] = request.frame_id;  // the camera's own numbering wins
    truth_ << line.dump() << '\n' << std::flush;
  }
}

}  // namespace startrack::fakecam
