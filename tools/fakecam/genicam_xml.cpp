#include "tools/fakecam/genicam_xml.hpp"

#include <arv.h>

#include <sstream>

#include "core/common/input_error.hpp"
#include "tools/fakecam/pixel_packing.hpp"

namespace startrack::fakecam {
namespace {

// One big-endian 32-bit register of the fake device.
void int_reg(std::ostringstream& xml, const std::string& name, unsigned address,
             const char* access) {
  xml << "  <IntReg Name=\"" << name << "\">\n"
      << "    <Address>0x" << std::hex << address << std::dec << "</Address>\n"
      << "    <Length>4</Length>\n    <AccessMode>" << access << "</AccessMode>\n"
      << "    <pPort>Device</pPort>\n    <Sign>Unsigned</Sign>\n"
      << "    <Endianess>BigEndian</Endianess>\n  </IntReg>\n";
}

void string_reg(std::ostringstream& xml, const std::string& name, unsigned address,
                unsigned length) {
  xml << "  <StringReg Name=\"" << name << "\" NameSpace=\"Standard\">\n"
      << "    <Address>0x" << std::hex << address << std::dec << "</Address>\n"
      << "    <Length>" << length << "</Length>\n    <AccessMode>RO</AccessMode>\n"
      << "    <pPort>Device</pPort>\n  </StringReg>\n";
}

// An Integer feature on a register, with a fixed minimum and a maximum from another node.
void integer(std::ostringstream& xml, const std::string& name, const std::string& reg, int min,
             const std::string& p_max) {
  xml << "  <Integer Name=\"" << name << "\" NameSpace=\"Standard\">\n"
      << "    <pValue>" << reg << "</pValue>\n";
  if (!p_max.empty()) xml << "    <Min>" << min << "</Min>\n    <pMax>" << p_max << "</pMax>\n";
  xml << "    <Inc>1</Inc>\n  </Integer>\n";
}

void enumeration(std::ostringstream& xml, const std::string& name, const std::string& reg,
                 const std::vector<std::pair<std::string, long long>>& entries) {
  xml << "  <Enumeration Name=\"" << name << "\" NameSpace=\"Standard\">\n";
  for (const auto& [entry, value] : entries) {
    xml << "    <EnumEntry Name=\"" << entry << "\" NameSpace=\"Standard\"><Value>" << value
        << "</Value></EnumEntry>\n";
  }
  xml << "    <pValue>" << reg << "</pValue>\n  </Enumeration>\n";
}

void command(std::ostringstream& xml, const std::string& name, const std::string& reg, int value) {
  xml << "  <Command Name=\"" << name << "\" NameSpace=\"Standard\">\n    <pValue>" << reg
      << "</pValue>\n    <CommandValue>" << value << "</CommandValue>\n  </Command>\n";
}

// A Float feature whose register holds round(value * scale) (a Converter node).
void scaled_float(std::ostringstream& xml, const std::string& name, const std::string& reg,
                  const std::string& to_register, const std::string& from_register, double min,
                  double max, const std::string& unit) {
  xml << "  <Float Name=\"" << name << "\" NameSpace=\"Standard\">\n    <pValue>" << name
      << "Converter</pValue>\n    <Min>" << min << "</Min>\n    <Max>" << max
      << "</Max>\n    <Unit>" << unit << "</Unit>\n  </Float>\n"
      << "  <Converter Name=\"" << name << "Converter\">\n    <FormulaTo>" << to_register
      << "</FormulaTo>\n    <FormulaFrom>" << from_register << "</FormulaFrom>\n    <pValue>" << reg
      << "</pValue>\n  </Converter>\n";
}

}  // namespace

const std::vector<std::string>& pixel_format_names() {
  static const std::vector<std::string> names{"Mono8", "Mono12", "Mono16", "Mono12p",
                                              "Mono12Packed"};
  return names;
}

std::string genicam_xml(const GenicamOptions& options) {
  std::vector<std::pair<std::string, long long>> formats;
  for (const auto& name : options.pixel_formats) {
    formats.emplace_back(name, static_cast<long long>(pixel_format_code(name, "--pixel-formats")));
  }
  if (formats.empty()) throw InputError("fakecam: at least one pixel format must be offered");

  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      << "<RegisterDescription ModelName=\"startrack-fakecam\" VendorName=\"startrack\"\n"
      << "  StandardNameSpace=\"None\" SchemaMajorVersion=\"1\" SchemaMinorVersion=\"0\"\n"
      << "  SchemaSubMinorVersion=\"1\" MajorVersion=\"1\" MinorVersion=\"0\"\n"
      << "  SubMinorVersion=\"0\" ToolTip=\"startrack fake star camera\" ProductGuid=\"0\"\n"
      << "  VersionGuid=\"0\" xmlns=\"http://www.genicam.org/GenApi/Version_1_0\">\n";
  xml << "  <Category Name=\"Root\" NameSpace=\"Standard\">\n";
  for (const char* feature :
       {"DeviceVendorName", "DeviceModelName", "DeviceID", "SensorWidth", "SensorHeight", "Width",
        "Height", "OffsetX", "OffsetY", "PixelFormat", "PayloadSize", "AcquisitionMode",
        "AcquisitionStart", "AcquisitionStop", "AcquisitionFrameRate", "TriggerSelector",
        "TriggerMode", "TriggerSource", "TriggerSoftware"}) {
    xml << "    <pFeature>" << feature << "</pFeature>\n";
  }
  if (options.exposure_feature) xml << "    <pFeature>ExposureTime</pFeature>\n";
  if (options.gain_feature) xml << "    <pFeature>Gain</pFeature>\n";
  xml << "  </Category>\n";

  string_reg(xml, "DeviceVendorName", 0x48, 32);
  string_reg(xml, "DeviceModelName", 0x68, 32);
  string_reg(xml, "DeviceID", 0xd8, 16);

  integer(xml, "SensorWidth", "SensorWidthRegister", 0, "");
  int_reg(xml, "SensorWidthRegister", ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, "RO");
  integer(xml, "SensorHeight", "SensorHeightRegister", 0, "");
  int_reg(xml, "SensorHeightRegister", ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, "RO");
  integer(xml, "Width", "WidthRegister", 1, "SensorWidth");
  int_reg(xml, "WidthRegister", ARV_FAKE_CAMERA_REGISTER_WIDTH, "RW");
  integer(xml, "Height", "HeightRegister", 1, "SensorHeight");
  int_reg(xml, "HeightRegister", ARV_FAKE_CAMERA_REGISTER_HEIGHT, "RW");
  integer(xml, "OffsetX", "OffsetXRegister", 0, "SensorWidth");
  int_reg(xml, "OffsetXRegister", ARV_FAKE_CAMERA_REGISTER_X_OFFSET, "RW");
  integer(xml, "OffsetY", "OffsetYRegister", 0, "SensorHeight");
  int_reg(xml, "OffsetYRegister", ARV_FAKE_CAMERA_REGISTER_Y_OFFSET, "RW");

  enumeration(xml, "PixelFormat", "PixelFormatRegister", formats);
  int_reg(xml, "PixelFormatRegister", ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, "RW");
  xml << "  <IntSwissKnife Name=\"PayloadSize\" NameSpace=\"Standard\">\n"
      << "    <pVariable Name=\"W\">Width</pVariable>\n"
      << "    <pVariable Name=\"H\">Height</pVariable>\n"
      << "    <pVariable Name=\"PF\">PixelFormat</pVariable>\n"
      << "    <Formula>W * H * ((PF&gt;&gt;16)&amp;0xFF) / 8</Formula>\n"
      << "  </IntSwissKnife>\n";

  enumeration(xml, "AcquisitionMode", "AcquisitionModeRegister",
              {{"Continuous", 1}, {"SingleFrame", 2}, {"MultiFrame", 3}});
  int_reg(xml, "AcquisitionModeRegister", ARV_FAKE_CAMERA_REGISTER_ACQUISITION_MODE, "RW");
  command(xml, "AcquisitionStart", "AcquisitionCommandRegister", 1);
  command(xml, "AcquisitionStop", "AcquisitionCommandRegister", 0);
  int_reg(xml, "AcquisitionCommandRegister", ARV_FAKE_CAMERA_REGISTER_ACQUISITION, "WO");
  // Frame period register in us: 1000 us .. 10 s, i.e. 0.1 .. 1000 frames per second.
  scaled_float(xml, "AcquisitionFrameRate", "AcquisitionFramePeriodRegister", "1000000 / FROM",
               "1000000 / TO", 0.1, 1000.0, "Hz");
  int_reg(xml, "AcquisitionFramePeriodRegister",
          ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US, "RW");

  enumeration(xml, "TriggerSelector", "TriggerSelectorInteger",
              {{"FrameStart", 0}, {"AcquisitionStart", 1}});
  xml << "  <Integer Name=\"TriggerSelectorInteger\"><Value>0</Value></Integer>\n";
  for (const auto& [name, offset] : std::vector<std::pair<std::string, unsigned>>{
           {"TriggerMode", 0x0}, {"TriggerSource", 0x4}}) {
    if (name == "TriggerMode") {
      enumeration(xml, name, name + "Register", {{"Off", 0}, {"On", 1}});
    } else {
      enumeration(xml, name, name + "Register", {{"Line0", 0}, {"Software", 1}});
    }
    xml << "  <IntReg Name=\"" << name << "Register\">\n    <Address>0x" << std::hex
        << (ARV_FAKE_CAMERA_REGISTER_TRIGGER_MODE + offset) << std::dec << "</Address>\n"
        << "    <pIndex Offset=\"0x20\">TriggerSelectorInteger</pIndex>\n"
        << "    <Length>4</Length>\n    <AccessMode>RW</AccessMode>\n"
        << "    <pPort>Device</pPort>\n    <Sign>Unsigned</Sign>\n"
        << "    <Endianess>BigEndian</Endianess>\n  </IntReg>\n";
  }
  command(xml, "TriggerSoftware", "TriggerSoftwareRegister", 1);
  int_reg(xml, "TriggerSoftwareRegister", ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, "WO");

  if (options.exposure_feature) {
    scaled_float(xml, "ExposureTime", "ExposureTimeRegister", "FROM", "TO", 10.0, 1.0e7, "us");
    int_reg(xml, "ExposureTimeRegister", ARV_FAKE_CAMERA_REGISTER_EXPOSURE_TIME_US, "RW");
  }
  if (options.gain_feature) {
    scaled_float(xml, "Gain", "GainRegister", "FROM * 100", "TO / 100", 0.0, 24.0, "dB");
    int_reg(xml, "GainRegister", ARV_FAKE_CAMERA_REGISTER_GAIN_RAW, "RW");
  }
  xml << "  <Port Name=\"Device\" NameSpace=\"Standard\">\n  </Port>\n</RegisterDescription>\n";
  return xml.str();
}

}  // namespace startrack::fakecam
