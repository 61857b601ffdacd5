#pragma once
// The GenICam description the fake camera serves (our own, not Aravis' stock
// arv-fake-camera.xml): the register addresses are those ArvFakeCamera implements
// (arvfakecamera.h), the features are SFNC names (ExposureTime in us, Gain in dB,
// AcquisitionFrameRate, Mono8/Mono12/Mono16/Mono12p/Mono12Packed), and a test can leave
// out a pixel format or a whole feature to see how a client copes with such a camera.

#include <string>
#include <vector>

namespace startrack::fakecam {

struct GenicamOptions {
  // Pixel formats offered, by PFNC name; each must be one of pixel_format_names().
  std::vector<std::string> pixel_formats{"Mono8", "Mono12", "Mono16", "Mono12p", "Mono12Packed"};
  bool exposure_feature = true;  // ExposureTime (us, 10 .. 1e7)
  bool gain_feature = true;      // Gain (dB, 0 .. 24, register in 1/100 dB)
  std::string model_name = "startrack fakecam";
};

// The names the fake camera can render, with their PFNC codes (ArvPixelFormat values).
const std::vector<std::string>& pixel_format_names();

// The XML document. Throws InputError naming an unknown pixel format name.
std::string genicam_xml(const GenicamOptions& options);

}  // namespace startrack::fakecam
