#include "plugins/aravis/camera_session.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <tuple>

#include "core/common/input_error.hpp"
#include "plugins/aravis/pixel_copy.hpp"

namespace startrack::plugins::aravis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string str(double value) {
  std::ostringstream text;
  text.precision(10);
  text << value;
  return text.str();
}

// Throws CameraUnavailable with `what` and the GError's message when `error` is set.
void check(GError*& error, const std::string& what) {
  if (error == nullptr) return;
  const std::string message = what + ": " + error->message;
  g_clear_error(&error);
  throw CameraUnavailable(message);
}

// The local IPv4 address on the camera's subnet (127.0.0.1 for a loopback camera), so the
// device is opened directly, without a discovery broadcast.
std::string interface_for(const std::string& camera_address) {
  in_addr camera{};
  inet_pton(AF_INET, camera_address.c_str(), &camera);
  if ((ntohl(camera.s_addr) >> 24) == 127) return "127.0.0.1";
  ifaddrs* list = nullptr;
  std::string found;
  if (getifaddrs(&list) == 0) {
    for (ifaddrs* it = list; it != nullptr && found.empty(); it = it->ifa_next) {
      if (it->ifa_addr == nullptr || it->ifa_netmask == nullptr ||
          it->ifa_addr->sa_family != AF_INET) {
        continue;
      }
      const auto addr = reinterpret_cast<sockaddr_in*>(it->ifa_addr)->sin_addr.s_addr;
      const auto mask = reinterpret_cast<sockaddr_in*>(it->ifa_netmask)->sin_addr.s_addr;
      if ((addr & mask) == (camera.s_addr & mask)) {
        char text[INET_ADDRSTRLEN] = {};
        inet_ntop(AF_INET, &addr, text, sizeof text);
        found = text;
      }
    }
    freeifaddrs(list);
  }
  if (found.empty()) {
    throw CameraUnavailable("no local network interface is on the subnet of camera address " +
                            camera_address);
  }
  return found;
}

class Configurator {
 public:
  Configurator(ArvCamera* camera, std::string key_path, AppliedSettings& applied)
      : camera_(camera), path_(std::move(key_path)), applied_(applied) {}

  bool has(const char* feature) {
    GError* error = nullptr;
    const bool available = arv_camera_is_feature_available(camera_, feature, &error);
    g_clear_error(&error);
    return available;
  }

  // An integer feature set from config key `key` and read back; out of range: InputError.
  std::int64_t set_integer(const char* feature, std::int64_t value, const std::string& key) {
    GError* error = nullptr;
    gint64 min = 0, max = 0;
    arv_camera_get_integer_bounds(camera_, feature, &min, &max, &error);
    check(error, std::string("reading the bounds of ") + feature);
    if (value < min || value > max) {
      throw InputError(path_ + "." + key + " " + std::to_string(value) + ": camera feature " +
                       feature + " = " + std::to_string(value) +
                       " is outside the camera's range [" + std::to_string(min) + ", " +
                       std::to_string(max) + "]");
    }
    const gint64 increment = arv_camera_get_integer_increment(camera_, feature, &error);
    g_clear_error(&error);
    if (increment > 1 && (value - min) % increment != 0) {
      throw InputError(path_ + "." + key + " " + std::to_string(value) + ": camera feature " +
                       feature + " takes steps of " + std::to_string(increment) + " from " +
                       std::to_string(min));
    }
    arv_camera_set_integer(camera_, feature, value, &error);
    check(error, std::string("setting ") + feature + " = " + std::to_string(value));
    const gint64 back = arv_camera_get_integer(camera_, feature, &error);
    check(error, std::string("reading back ") + feature);
    if (back != value) {
      throw InputError(path_ + "." + key + " " + std::to_string(value) + ": camera feature " +
                       feature + " reads back " + std::to_string(back));
    }
    return back;
  }

  std::int64_t get_integer(const char* feature) {
    GError* error = nullptr;
    const gint64 value = arv_camera_get_integer(camera_, feature, &error);
    check(error, std::string("reading ") + feature);
    return value;
  }

  // A float feature in its own unit (value * scale of the config's unit), read back and
  // returned in the config's unit. Absent feature: warning (optional) and NaN.
  double set_float(const char* feature, double config_value, double scale, const std::string& key,
                   const std::string& unit) {
    const double value = config_value * scale;
    GError* error = nullptr;
    double min = 0.0, max = 0.0;
    arv_camera_get_float_bounds(camera_, feature, &min, &max, &error);
    check(error, std::string("reading the bounds of ") + feature);
    if (value < min || value > max) {
      throw InputError(path_ + "." + key + " " + str(config_value) + ": camera feature " + feature +
                       " = " + str(value) + " " + unit + " is outside the camera's range [" +
                       str(min) + ", " + str(max) + "] " + unit);
    }
    arv_camera_set_float(camera_, feature, value, &error);
    check(error, std::string("setting ") + feature + " = " + str(value));
    const double back = arv_camera_get_float(camera_, feature, &error);
    check(error, std::string("reading back ") + feature);
    if (std::abs(back - value) > 1e-6 * std::max(1.0, std::abs(value))) {
      applied_.warnings.push_back(path_ + "." + key + " " + str(config_value) +
                                  ": camera feature " + feature + " set to " + str(value) + " " +
                                  unit + " reads back " + str(back) + " " + unit);
    }
    return back / scale;
  }

  double get_float(const char* feature) {
    GError* error = nullptr;
    const double value = arv_camera_get_float(camera_, feature, &error);
    check(error, std::string("reading ") + feature);
    return value;
  }

  void set_enum(const char* feature, const char* value, const std::string& key) {
    GError* error = nullptr;
    if (!arv_camera_is_enumeration_entry_available(camera_, feature, value, &error)) {
      g_clear_error(&error);
      throw InputError(path_ + "." + key + ": camera feature " + feature + " has no entry " +
                       value + available(feature));
    }
    arv_camera_set_string(camera_, feature, value, &error);
    check(error, std::string("setting ") + feature + " = " + value);
    const char* back = arv_camera_get_string(camera_, feature, &error);
    check(error, std::string("reading back ") + feature);
    if (back == nullptr || std::string(back) != value) {
      throw InputError(path_ + "." + key + ": camera feature " + feature + " set to " + value +
                       " reads back " + (back ? back : "nothing"));
    }
  }

  std::string available(const char* feature) {
    GError* error = nullptr;
    guint n = 0;
    const char** entries =
        arv_camera_dup_available_enumerations_as_strings(camera_, feature, &n, &error);
    g_clear_error(&error);
    std::string list;
    for (guint i = 0; i < n; ++i) list += (i ? ", " : "") + std::string(entries[i]);
    g_free(entries);
    return " (the camera offers: " + (list.empty() ? std::string("none") : list) + ")";
  }

  void warn(const std::string& text) { applied_.warnings.push_back(text); }

 private:
  ArvCamera* camera_;
  std::string path_;
  AppliedSettings& applied_;
};

// ---- the stages of CameraSession::configure, in order ------------------------------------

// Vendor, model and serial: the camera id of messages.
void read_identity(ArvCamera* camera, const AravisSettings& s, AppliedSettings& a) {
  GError* error = nullptr;
  // A string feature's text only when the read succeeded (after a failed read Aravis'
  // buffer is not terminated), at most the GigE Vision bootstrap field's length.
  const auto text = [&](const char* value, std::size_t max_length) {
    const bool ok = error == nullptr && value != nullptr;
    g_clear_error(&error);
    return ok ? std::string(value, strnlen(value, max_length)) : std::string("?");
  };
  const std::string vendor = text(arv_camera_get_vendor_name(camera, &error), 32);
  const std::string model = text(arv_camera_get_model_name(camera, &error), 32);
  const std::string serial = text(arv_camera_get_device_serial_number(camera, &error), 16);
  a.camera_id = vendor + " " + model + " " + serial + " (" + s.camera_name() + ")";
}

// The pixel format asked for, read back.
void apply_pixel_format(ArvCamera* camera, Configurator& c, const AravisSettings& s,
                        const std::string& path, AppliedSettings& a) {
  GError* error = nullptr;
  // Pixel format: the one asked for; Mono12 falls back to a packed 12-bit format the camera
  // offers (unpacked on arrival).
  std::string format = s.pixel_format;
  const auto offers = [&](const std::string& name) {
    const bool yes =
        arv_camera_is_enumeration_entry_available(camera, "PixelFormat", name.c_str(), &error);
    g_clear_error(&error);
    return yes;
  };
  if (!c.has("PixelFormat")) {
    throw InputError(path + ".pixel_format " + format + ": the camera has no PixelFormat feature");
  }
  if (!offers(format) && format == "Mono12") {
    for (const char* packed : {"Mono12p", "Mono12Packed"}) {
      if (offers(packed)) {
        format = packed;
        break;
      }
    }
  }
  if (!offers(format)) {
    throw InputError(path + ".pixel_format " + s.pixel_format +
                     ": camera feature PixelFormat has no entry " + s.pixel_format +
                     c.available("PixelFormat"));
  }
  c.set_enum("PixelFormat", format.c_str(), "pixel_format");
  a.pixel_format = format;
  a.pixel_format_code = *pixel_format_of(format);
}

// The region of interest (width, height, offsets), read back.
void apply_region(Configurator& c, const AravisSettings& s, const std::string& path,
                  AppliedSettings& a) {
  // Region: offsets to 0 first so that any width fits, then the size, then the offsets.
  if (s.width || s.height || s.offset_x || s.offset_y) {
    if (c.has("OffsetX")) c.set_integer("OffsetX", 0, "offset_x");
    if (c.has("OffsetY")) c.set_integer("OffsetY", 0, "offset_y");
  }
  for (const auto& [feature, value, key] :
       {std::tuple{"Width", s.width, "width"}, std::tuple{"Height", s.height, "height"},
        std::tuple{"OffsetX", s.offset_x, "offset_x"},
        std::tuple{"OffsetY", s.offset_y, "offset_y"}}) {
    if (!value) continue;
    if (!c.has(feature)) {
      throw InputError(path + "." + key + " " + std::to_string(*value) +
                       ": the camera has no feature " + feature);
    }
    c.set_integer(feature, *value, key);
  }
  a.width = static_cast<int>(c.get_integer("Width"));
  a.height = static_cast<int>(c.get_integer("Height"));
  a.offset_x = c.has("OffsetX") ? static_cast<int>(c.get_integer("OffsetX")) : 0;
  a.offset_y = c.has("OffsetY") ? static_cast<int>(c.get_integer("OffsetY")) : 0;
  if (significant_bits_of(a.pixel_format_code) == 12 && a.pixel_format_code != kMono12 &&
      a.width % 2 != 0) {
    throw InputError(path + ".width " + std::to_string(a.width) + ": packed format " +
                     a.pixel_format + " needs an even width");
  }
}

// Exposure and gain with their automatic modes off, read back.
void apply_exposure_and_gain(ArvCamera* camera, Configurator& c, const AravisSettings& s,
                             const std::string& path, AppliedSettings& a) {
  GError* error = nullptr;
  // Exposure (SFNC ExposureTime, older cameras ExposureTimeAbs; both in us) and gain.
  const char* exposure_feature = c.has("ExposureTime")      ? "ExposureTime"
                                 : c.has("ExposureTimeAbs") ? "ExposureTimeAbs"
                                                            : nullptr;
  a.exposure_s = kNaN;
  if (exposure_feature == nullptr) {
    if (s.exposure_s) {
      c.warn(path + ".exposure_s " + str(*s.exposure_s) +
             ": the camera has no exposure feature (ExposureTime or ExposureTimeAbs); "
             "exposure unknown, frame times use exposure 0");
    }
  } else {
    if (c.has("ExposureAuto")) {
      arv_camera_set_string(camera, "ExposureAuto", "Off", &error);
      g_clear_error(&error);
    }
    a.exposure_s = s.exposure_s
                       ? c.set_float(exposure_feature, *s.exposure_s, 1e6, "exposure_s", "us")
                       : c.get_float(exposure_feature) * 1e-6;
  }
  const char* gain_feature = c.has("Gain") ? "Gain" : c.has("GainRaw") ? "GainRaw" : nullptr;
  a.gain = kNaN;
  if (gain_feature == nullptr) {
    if (s.gain)
      c.warn(path + ".gain " + str(*s.gain) + ": the camera has no Gain feature; ignored");
  } else if (std::string(gain_feature) == "Gain") {
    if (c.has("GainAuto")) {
      arv_camera_set_string(camera, "GainAuto", "Off", &error);
      g_clear_error(&error);
    }
    a.gain = s.gain ? c.set_float("Gain", *s.gain, 1.0, "gain", "") : c.get_float("Gain");
  } else {
    a.gain = s.gain ? static_cast<double>(c.set_integer("GainRaw", std::llround(*s.gain), "gain"))
                    : static_cast<double>(c.get_integer("GainRaw"));
  }
}

// Free-run or software trigger, and the frame rate.
void apply_trigger_and_rate(ArvCamera* camera, Configurator& c, const AravisSettings& s,
                            const std::string& path, AppliedSettings& a) {
  GError* error = nullptr;
  // Trigger and rate.
  if (c.has("AcquisitionMode")) c.set_enum("AcquisitionMode", "Continuous", "trigger");
  if (c.has("TriggerSelector") && c.has("TriggerMode")) {
    c.set_enum("TriggerSelector", "FrameStart", "trigger");
    if (s.trigger == TriggerMode::kSoftware) {
      c.set_enum("TriggerMode", "On", "trigger");
      c.set_enum("TriggerSource", "Software", "trigger");
    } else {
      c.set_enum("TriggerMode", "Off", "trigger");
    }
  } else if (s.trigger == TriggerMode::kSoftware) {
    throw InputError(path + ".trigger software: the camera has no TriggerMode feature");
  }
  a.frame_rate_hz = kNaN;
  if (c.has("AcquisitionFrameRate")) {
    if (c.has("AcquisitionFrameRateEnable")) {
      arv_camera_set_boolean(camera, "AcquisitionFrameRateEnable", TRUE, &error);
      g_clear_error(&error);
    }
    a.frame_rate_hz =
        (s.frame_rate_hz && s.trigger == TriggerMode::kFreeRun)
            ? c.set_float("AcquisitionFrameRate", *s.frame_rate_hz, 1.0, "frame_rate_hz", "Hz")
            : c.get_float("AcquisitionFrameRate");
  } else if (s.frame_rate_hz && s.trigger == TriggerMode::kFreeRun) {
    c.warn(path + ".frame_rate_hz " + str(*s.frame_rate_hz) +
           ": the camera has no AcquisitionFrameRate feature; it runs at its own rate");
  }
  if (s.trigger == TriggerMode::kSoftware) a.frame_rate_hz = s.frame_rate_hz.value_or(kNaN);
}

// GigE Vision transport: packet size and inter-packet delay, read back.
void apply_transport(ArvCamera* camera, Configurator& c, const AravisSettings& s,
                     const std::string& path, AppliedSettings& a) {
  GError* error = nullptr;
  // Transport: packet size and inter-packet delay.
  if (arv_camera_is_gv_device(camera)) {
    if (s.packet_size) {
      if (c.has("GevSCPSPacketSize")) {
        c.set_integer("GevSCPSPacketSize", *s.packet_size, "packet_size");
      } else {
        arv_camera_gv_set_packet_size(camera, *s.packet_size, &error);
        check(error, "setting the packet size " + std::to_string(*s.packet_size));
      }
    }
    a.packet_size = static_cast<int>(arv_camera_gv_get_packet_size(camera, &error));
    check(error, "reading the packet size");
    if (s.packet_size && a.packet_size != *s.packet_size) {
      throw InputError(path + ".packet_size " + std::to_string(*s.packet_size) +
                       ": the camera's GevSCPSPacketSize reads back " +
                       std::to_string(a.packet_size));
    }
    if (c.has("GevSCPD")) {
      if (s.packet_delay_ns) {
        arv_camera_gv_set_packet_delay(camera, *s.packet_delay_ns, &error);
        check(error, "setting GevSCPD for packet_delay_ns " + std::to_string(*s.packet_delay_ns));
      }
      a.packet_delay_ns = arv_camera_gv_get_packet_delay(camera, &error);
      g_clear_error(&error);
    } else if (s.packet_delay_ns) {
      c.warn(path + ".packet_delay_ns " + std::to_string(*s.packet_delay_ns) +
             ": the camera has no GevSCPD feature; no inter-packet delay");
    }
  }
}

// PTP enabled for time mode ptp; its state read back.
void apply_ptp(ArvCamera* camera, Configurator& c, const AravisSettings& s, const std::string& path,
               AppliedSettings& a) {
  GError* error = nullptr;
  // PTP: the feature name (SFNC PtpEnable, older GevIEEE1588); enabled only for mode ptp.
  a.ptp_feature = c.has("PtpEnable") ? "PtpEnable" : c.has("GevIEEE1588") ? "GevIEEE1588" : "";
  if (s.time_mode == TimeMode::kPtp) {
    if (a.ptp_feature.empty()) {
      throw InputError(path +
                       ".time.mode ptp: the camera has no PTP feature (PtpEnable or "
                       "GevIEEE1588)");
    }
    arv_camera_set_boolean(camera, a.ptp_feature.c_str(), TRUE, &error);
    check(error, "enabling " + a.ptp_feature);
  }
  if (!a.ptp_feature.empty()) {
    a.ptp_enabled = arv_camera_get_boolean(camera, a.ptp_feature.c_str(), &error);
    g_clear_error(&error);
  }
}

// The stream and its buffer pool, then acquisition. `stream` is set as soon as it exists, so
// that the caller releases it when a later step throws.
void start_stream(ArvCamera* camera, const AravisSettings& s, const std::string& path,
                  const AppliedSettings& a, ArvStream*& stream) {
  GError* error = nullptr;
  // Stream and buffer pool.
  stream = arv_camera_create_stream(camera, nullptr, nullptr, &error);
  check(error, "creating the stream");
  if (stream == nullptr) throw CameraUnavailable("creating the stream failed");
  if (ARV_IS_GV_STREAM(stream)) {
    GObjectClass* klass = G_OBJECT_GET_CLASS(stream);
    if (g_object_class_find_property(klass, "frame-retention") != nullptr) {
      g_object_set(stream, "frame-retention",
                   static_cast<guint>(std::lround(s.frame_timeout_s * 1e6)), nullptr);
    }
    if (g_object_class_find_property(klass, "socket-buffer") != nullptr) {
      g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, nullptr);
    }
  }
  const guint payload = arv_camera_get_payload(camera, &error);
  check(error, "reading PayloadSize");
  if (payload < payload_size_of(a.width, a.height, a.pixel_format_code)) {
    throw InputError(path + ": camera PayloadSize " + std::to_string(payload) +
                     " bytes is less than " + std::to_string(a.width) + "x" +
                     std::to_string(a.height) + " " + a.pixel_format);
  }
  for (int i = 0; i < s.buffers; ++i)
    arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));
  arv_camera_start_acquisition(camera, &error);
  check(error, "starting acquisition");
}

}  // namespace

CameraSession::CameraSession(const AravisSettings& settings, const std::string& key_path) {
  GError* error = nullptr;
  if (!settings.address.empty()) {
    const std::string local = interface_for(settings.address);
    GInetAddress* interface_address = g_inet_address_new_from_string(local.c_str());
    GInetAddress* device_address = g_inet_address_new_from_string(settings.address.c_str());
    ArvDevice* device = arv_gv_device_new(interface_address, device_address, &error);
    g_object_unref(interface_address);
    g_object_unref(device_address);
    check(error, "no GigE Vision camera answers at " + settings.address);
    if (device == nullptr) throw CameraUnavailable("no GigE Vision camera at " + settings.address);
    camera_ = arv_camera_new_with_device(device, &error);
    g_object_unref(device);  // the camera holds its own reference
  } else {
    const std::string& name = settings.device_id.empty() ? settings.serial : settings.device_id;
    camera_ = arv_camera_new(name.c_str(), &error);
  }
  if (error != nullptr || camera_ == nullptr) {
    if (camera_ != nullptr) g_object_unref(camera_);
    camera_ = nullptr;
    check(error, "cannot open the camera (" + settings.camera_name() + ")");
    throw CameraUnavailable("cannot open the camera (" + settings.camera_name() + ")");
  }
  try {
    control_lost_handler_ = g_signal_connect(arv_camera_get_device(camera_), "control-lost",
                                             G_CALLBACK(&CameraSession::on_control_lost), this);
    configure(settings, key_path);
  } catch (...) {
    if (stream_ != nullptr) g_object_unref(stream_);
    g_signal_handler_disconnect(arv_camera_get_device(camera_), control_lost_handler_);
    g_object_unref(camera_);
    throw;
  }
}

CameraSession::~CameraSession() {
  if (!abandoned_) {
    GError* error = nullptr;
    arv_camera_stop_acquisition(camera_, &error);
    g_clear_error(&error);
  }
  if (stream_ != nullptr) g_object_unref(stream_);  // joins the stream thread, frees buffers
  g_signal_handler_disconnect(arv_camera_get_device(camera_), control_lost_handler_);
  g_object_unref(camera_);
}

void CameraSession::on_control_lost(void*, void* self) {
  static_cast<CameraSession*>(self)->control_lost_ = true;
}

void CameraSession::configure(const AravisSettings& s, const std::string& path) {
  Configurator c(camera_, path, applied_);
  read_identity(camera_, s, applied_);
  apply_pixel_format(camera_, c, s, path, applied_);
  apply_region(c, s, path, applied_);
  apply_exposure_and_gain(camera_, c, s, path, applied_);
  apply_trigger_and_rate(camera_, c, s, path, applied_);
  apply_transport(camera_, c, s, path, applied_);
  apply_ptp(camera_, c, s, path, applied_);
  start_stream(camera_, s, path, applied_, stream_);
}

ArvBuffer* CameraSession::pop(std::uint64_t timeout_us) {
  return arv_stream_timeout_pop_buffer(stream_, timeout_us);
}

void CameraSession::push(ArvBuffer* buffer) {
  arv_stream_push_buffer(stream_, buffer);
}

bool CameraSession::software_trigger() {
  GError* error = nullptr;
  arv_camera_software_trigger(camera_, &error);
  const bool ok = error == nullptr;
  g_clear_error(&error);
  return ok;
}

std::string CameraSession::ptp_status() {
  if (applied_.ptp_feature.empty()) return "";
  const char* feature = applied_.ptp_feature == "PtpEnable" ? "PtpStatus" : "GevIEEE1588Status";
  GError* error = nullptr;
  const char* status = arv_camera_get_string(camera_, feature, &error);
  const std::string result = (error == nullptr && status != nullptr) ? status : "";
  g_clear_error(&error);
  return result;
}

double CameraSession::ptp_offset_from_master_s() {
  GError* error = nullptr;
  if (!arv_camera_is_feature_available(camera_, "PtpOffsetFromMaster", &error)) {
    g_clear_error(&error);
    return kNaN;
  }
  const gint64 offset_ns = arv_camera_get_integer(camera_, "PtpOffsetFromMaster", &error);
  const bool ok = error == nullptr;
  g_clear_error(&error);
  return ok ? static_cast<double>(offset_ns) * 1e-9 : kNaN;
}

std::map<std::string, std::uint64_t> CameraSession::stream_statistics() const {
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
  std::map<std::string, std::uint64_t> stats{{"stream_completed", completed},
                                             {"stream_failures", failures},
                                             {"stream_underruns", underruns}};
  if (ARV_IS_GV_STREAM(stream_)) {
    guint64 resent = 0, missing = 0;
    arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
    stats["stream_resent_packets"] = resent;
    stats["stream_missing_packets"] = missing;
  }
  return stats;
}

}  // namespace startrack::plugins::aravis
