// The FITS primary-image reader. See fits_reader.hpp; the format is the FITS Standard 4.0
// (sections 3.3 primary header, 4.1 card images, 5.2 data arrays, big-endian, two's
// complement integers and IEEE-754 floats).
#include "adapters/fits/fits_reader.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "adapters/fits/raster_codecs.hpp"
#include "core/common/input_error.hpp"

namespace startrack::adapters::detail {
namespace {

constexpr std::size_t kBlockBytes = 2880;  // a FITS logical record
constexpr std::size_t kCardBytes = 80;
constexpr std::size_t kMaxHeaderBlocks = 1000;  // 36000 cards: far beyond any frame's header

struct FitsLayout {
  int bitpix = 0;
  long long width_px = 0;
  long long height_px = 0;
  double bzero = 0.0;
  double bscale = 1.0;
  std::size_t data_start = 0;  // bytes from the start of the file
  std::size_t data_bytes = 0;
  std::vector<FitsCard> cards;

  std::size_t raw_bytes_per_pixel() const { return static_cast<std::size_t>(std::abs(bitpix)) / 8; }
  image::PixelType pixel_type() const {
    if (bitpix == 8 && bzero == 0.0 && bscale == 1.0) return image::PixelType::kU8;
    if (bitpix == 16 && bzero == 32768.0 && bscale == 1.0) return image::PixelType::kU16;
    return image::PixelType::kF32;
  }
};

std::string_view trimmed(std::string_view text) {
  const auto first = text.find_first_not_of(' ');
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(' ');
  return text.substr(first, last - first + 1);
}

// One 80-character card: name, value text (string quotes removed, '' -> ') and comment.
FitsCard parse_card(std::string_view card) {
  FitsCard out;
  out.name = std::string(trimmed(card.substr(0, 8)));
  if (card.substr(8, 2) != "= ") {
    out.comment = std::string(trimmed(card.substr(8)));
    return out;
  }
  std::string_view rest = card.substr(10);
  const auto start = rest.find_first_not_of(' ');
  if (start != std::string_view::npos && rest[start] == '\'') {
    std::size_t i = start + 1;
    for (; i < rest.size(); ++i) {
      if (rest[i] != '\'') {
        out.value += rest[i];
      } else if (i + 1 < rest.size() && rest[i + 1] == '\'') {
        out.value += '\'';
        ++i;
      } else {
        break;
      }
    }
    while (!out.value.empty() && out.value.back() == ' ') out.value.pop_back();
    rest = i < rest.size() ? rest.substr(i + 1) : std::string_view{};
    const auto slash = rest.find('/');
    if (slash != std::string_view::npos) out.comment = std::string(trimmed(rest.substr(slash + 1)));
    return out;
  }
  const auto slash = rest.find('/');
  out.value = std::string(trimmed(rest.substr(0, slash)));
  if (slash != std::string_view::npos) out.comment = std::string(trimmed(rest.substr(slash + 1)));
  return out;
}

const FitsCard* find_card(const std::vector<FitsCard>& cards, std::string_view name) {
  for (const FitsCard& c : cards) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

// A numeric header value (FITS allows a 'D' exponent); InputError naming the file and key.
double number_of(const std::vector<FitsCard>& cards, std::string_view key, std::string_view name,
                 std::optional<double> fallback = std::nullopt) {
  const FitsCard* card = find_card(cards, key);
  if (card == nullptr) {
    if (fallback) return *fallback;
    throw InputError(std::string(name) + ": FITS header has no " + std::string(key) +
                     " keyword; not a readable FITS file");
  }
  std::string text = card->value;
  std::replace(text.begin(), text.end(), 'D', 'E');
  std::replace(text.begin(), text.end(), 'd', 'e');
  if (!text.empty() && text.front() == '+') text.erase(0, 1);
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    throw InputError(std::string(name) + ": FITS keyword " + std::string(key) + " = '" +
                     card->value + "' is not a number");
  }
  return value;
}

long long integer_of(const std::vector<FitsCard>& cards, std::string_view key,
                     std::string_view name) {
  const double value = number_of(cards, key, name);
  if (value != std::floor(value) || std::abs(value) > 9.0e15) {
    throw InputError(std::string(name) + ": FITS keyword " + std::string(key) + " = " +
                     find_card(cards, key)->value + " is not an integer");
  }
  return static_cast<long long>(value);
}

// The layout once the END card is within `blocks` (whole blocks read so far), else nullopt.
std::optional<FitsLayout> parse_header(std::span<const std::byte> blocks, std::string_view name) {
  std::vector<FitsCard> cards;
  const auto* text = reinterpret_cast<const char*>(blocks.data());
  for (std::size_t at = 0; at + kCardBytes <= blocks.size(); at += kCardBytes) {
    const std::string_view card(text + at, kCardBytes);
    if (trimmed(card.substr(0, 8)) != "END") {
      cards.push_back(parse_card(card));
      continue;
    }
    FitsLayout layout;
    layout.data_start = (at / kBlockBytes + 1) * kBlockBytes;
    layout.cards = std::move(cards);
    const long long bitpix = integer_of(layout.cards, "BITPIX", name);
    if (bitpix != 8 && bitpix != 16 && bitpix != 32 && bitpix != 64 && bitpix != -32 &&
        bitpix != -64) {
      throw InputError(std::string(name) + ": FITS BITPIX = " + std::to_string(bitpix) +
                       " is not one of 8, 16, 32, 64, -32, -64");
    }
    layout.bitpix = static_cast<int>(bitpix);
    const long long naxis = integer_of(layout.cards, "NAXIS", name);
    const long long naxis3 = naxis == 3 ? integer_of(layout.cards, "NAXIS3", name) : 1;
    if (naxis != 2 && !(naxis == 3 && naxis3 == 1)) {
      throw InputError(std::string(name) + ": FITS primary image has NAXIS = " +
                       std::to_string(naxis) + "; a 2-D frame is needed");
    }
    layout.width_px = integer_of(layout.cards, "NAXIS1", name);
    layout.height_px = integer_of(layout.cards, "NAXIS2", name);
    check_dimensions(name, layout.width_px, layout.height_px);
    layout.bzero = number_of(layout.cards, "BZERO", name, 0.0);
    layout.bscale = number_of(layout.cards, "BSCALE", name, 1.0);
    layout.data_bytes =
        static_cast<std::size_t>(layout.width_px * layout.height_px) * layout.raw_bytes_per_pixel();
    return layout;
  }
  return std::nullopt;
}

template <typename Unsigned>
Unsigned big_endian(const std::byte* at) {
  Unsigned value = 0;
  std::memcpy(&value, at, sizeof value);
  if constexpr (std::endian::native == std::endian::little) {
    if constexpr (sizeof value == 2) value = __builtin_bswap16(value);
    if constexpr (sizeof value == 4) value = __builtin_bswap32(value);
    if constexpr (sizeof value == 8) value = __builtin_bswap64(value);
  }
  return value;
}

// The physical value of raw pixel i (BZERO + BSCALE * stored value).
double physical(const FitsLayout& layout, const std::byte* raw, std::size_t i) {
  double stored = 0.0;
  switch (layout.bitpix) {
    case 8:
      stored = static_cast<double>(std::to_integer<std::uint8_t>(raw[i]));
      break;
    case 16:
      stored =
          static_cast<double>(std::bit_cast<std::int16_t>(big_endian<std::uint16_t>(raw + 2 * i)));
      break;
    case 32:
      stored =
          static_cast<double>(std::bit_cast<std::int32_t>(big_endian<std::uint32_t>(raw + 4 * i)));
      break;
    case 64:
      stored =
          static_cast<double>(std::bit_cast<std::int64_t>(big_endian<std::uint64_t>(raw + 8 * i)));
      break;
    case -32:
      stored = static_cast<double>(std::bit_cast<float>(big_endian<std::uint32_t>(raw + 4 * i)));
      break;
    default:
      stored = std::bit_cast<double>(big_endian<std::uint64_t>(raw + 8 * i));
      break;
  }
  return layout.bzero + layout.bscale * stored;
}

// Converts the raw data unit into `out` (allocated by the caller). `raw` may be out's own
// buffer when a raw pixel is as wide as an output pixel: pixel i is read before it is written.
void convert(const FitsLayout& layout, const std::byte* raw, image::Image& out) {
  const std::size_t n = out.pixel_count();
  switch (out.type()) {
    case image::PixelType::kU8:
      if (raw != out.data()) std::memcpy(out.data(), raw, n);
      break;
    case image::PixelType::kU16: {
      auto* words = out.row<std::uint16_t>(0);
      for (std::size_t i = 0; i < n; ++i) {
        words[i] = static_cast<std::uint16_t>(big_endian<std::uint16_t>(raw + 2 * i) ^ 0x8000u);
      }
      break;
    }
    case image::PixelType::kF32: {
      auto* values = out.row<float>(0);
      for (std::size_t i = 0; i < n; ++i) values[i] = static_cast<float>(physical(layout, raw, i));
      break;
    }
  }
}

LoadedImage allocate(FitsLayout& layout) {
  LoadedImage image;
  image.format = "fits";
  const image::PixelType type = layout.pixel_type();
  image.bit_depth = type == image::PixelType::kU8 ? 8 : (type == image::PixelType::kU16 ? 16 : 32);
  image.pixels =
      image::Image(static_cast<int>(layout.width_px), static_cast<int>(layout.height_px), type);
  image.header = std::move(layout.cards);
  return image;
}

void check_size(const FitsLayout& layout, std::uintmax_t available, std::string_view name) {
  if (available < layout.data_start + layout.data_bytes) {
    throw InputError(std::string(name) + ": truncated FITS file: " + std::to_string(available) +
                     " bytes, the header declares " +
                     std::to_string(layout.data_start + layout.data_bytes));
  }
}

[[noreturn]] void throw_no_end(std::string_view name) {
  throw InputError(std::string(name) +
                   ": not a readable FITS file (no END card in the primary header)");
}

}  // namespace

LoadedImage decode_fits(std::span<const std::byte> bytes, std::string_view name) {
  const std::size_t header_bytes =
      std::min(bytes.size() / kBlockBytes, kMaxHeaderBlocks) * kBlockBytes;
  std::optional<FitsLayout> layout = parse_header(bytes.first(header_bytes), name);
  if (!layout) throw_no_end(name);
  check_size(*layout, bytes.size(), name);
  LoadedImage image = allocate(*layout);
  convert(*layout, bytes.data() + layout->data_start, image.pixels);
  return image;
}

LoadedImage read_fits_file(const std::filesystem::path& path, std::uintmax_t size_bytes) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot open");
  std::vector<std::byte> header;
  std::optional<FitsLayout> layout;
  while (!layout && header.size() < kMaxHeaderBlocks * kBlockBytes) {
    const std::size_t at = header.size();
    header.resize(at + kBlockBytes);
    in.read(reinterpret_cast<char*>(header.data() + at), static_cast<std::streamsize>(kBlockBytes));
    if (in.gcount() != static_cast<std::streamsize>(kBlockBytes)) throw_no_end(name);
    layout = parse_header(header, name);
  }
  if (!layout) throw_no_end(name);
  check_size(*layout, size_bytes, name);
  LoadedImage image = allocate(*layout);
  const bool in_place =
      layout->raw_bytes_per_pixel() == image::bytes_per_pixel(image.pixels.type());
  std::vector<std::byte> widened;
  std::byte* raw = image.pixels.data();
  if (!in_place) {
    widened.resize(layout->data_bytes);
    raw = widened.data();
  }
  in.seekg(static_cast<std::streamoff>(layout->data_start));
  in.read(reinterpret_cast<char*>(raw), static_cast<std::streamsize>(layout->data_bytes));
  if (!in || in.gcount() != static_cast<std::streamsize>(layout->data_bytes)) {
    throw InputError(name + ": cannot read the pixels (truncated file?)");
  }
  convert(*layout, raw, image.pixels);
  return image;
}

}  // namespace startrack::adapters::detail
