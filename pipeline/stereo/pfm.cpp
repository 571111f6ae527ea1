#include "pipeline/stereo/pfm.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "common/files.h"

namespace pv {
namespace {

bool isSpace(char c) { return c == ' ' || c == '\n' || c == '\r' || c == '\t'; }

// The next whitespace-separated token of the header; pos ends on the single whitespace
// character that terminates it (the data starts right after the scale's terminator).
std::string_view token(std::string_view s, size_t& pos) {
  while (pos < s.size() && isSpace(s[pos])) ++pos;
  const size_t start = pos;
  while (pos < s.size() && !isSpace(s[pos])) ++pos;
  return s.substr(start, pos - start);
}

uint32_t byteSwap(uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

}  // namespace

std::string encodePfm(const cv::Mat& image) {
  CV_Assert(image.depth() == CV_32F && (image.channels() == 1 || image.channels() == 3));
  const int cn = image.channels();
  std::string out = std::string(cn == 1 ? "Pf" : "PF") + "\n" + std::to_string(image.cols) + " " +
                    std::to_string(image.rows) + "\n-1.0\n";
  const size_t rowBytes = static_cast<size_t>(image.cols) * cn * sizeof(float);
  const size_t header = out.size();
  out.resize(header + rowBytes * image.rows);
  const float inf = std::numeric_limits<float>::infinity();
  for (int y = 0; y < image.rows; ++y) {
    const float* src = image.ptr<float>(image.rows - 1 - y);
    char* dst = out.data() + header + rowBytes * y;
    for (int i = 0; i < image.cols * cn; ++i) {
      const float v = std::isnan(src[i]) ? inf : src[i];
      uint32_t bits = std::bit_cast<uint32_t>(v);
      if constexpr (std::endian::native == std::endian::big) bits = byteSwap(bits);
      std::memcpy(dst + i * sizeof(float), &bits, sizeof(bits));
    }
  }
  return out;
}

Expected<cv::Mat> decodePfm(std::string_view bytes, const std::string& name) {
  auto bad = [&](const std::string& what) { return fail(Errc::kParse, name + ": not a PFM file (" + what + ")"); };
  size_t pos = 0;
  const std::string_view magic = token(bytes, pos);
  if (magic != "Pf" && magic != "PF") return bad("header must start with Pf or PF");
  const int cn = magic == "Pf" ? 1 : 3;
  auto integer = [&](int& v) {
    const std::string_view t = token(bytes, pos);
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    return ec == std::errc() && p == t.data() + t.size() && v > 0 && v <= (1 << 16);
  };
  int w = 0, h = 0;
  if (!integer(w) || !integer(h)) return bad("width and height must be positive integers up to 65536");
  const std::string scaleText(token(bytes, pos));
  char* end = nullptr;
  const double scale = std::strtod(scaleText.c_str(), &end);
  if (scaleText.empty() || end != scaleText.c_str() + scaleText.size() || scale == 0 || !std::isfinite(scale))
    return bad("scale must be a non-zero number");
  if (pos >= bytes.size()) return bad("no pixel data");
  ++pos;  // the single whitespace after the scale
  const bool little = scale < 0;
  const size_t rowBytes = static_cast<size_t>(w) * cn * sizeof(float);
  if (bytes.size() - pos < rowBytes * h)
    return bad("pixel data is " + std::to_string(bytes.size() - pos) + " bytes, expected " +
               std::to_string(rowBytes * h));
  const bool swap = little != (std::endian::native == std::endian::little);
  cv::Mat image(h, w, CV_32FC(cn));
  for (int y = 0; y < h; ++y) {
    const char* src = bytes.data() + pos + rowBytes * (h - 1 - y);
    float* dst = image.ptr<float>(y);
    for (int i = 0; i < w * cn; ++i) {
      uint32_t bits;
      std::memcpy(&bits, src + i * sizeof(float), sizeof(bits));
      if (swap) bits = byteSwap(bits);
      dst[i] = std::bit_cast<float>(bits);
    }
  }
  return image;
}

Expected<void> writePfm(const std::filesystem::path& path, const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_32F || (image.channels() != 1 && image.channels() != 3))
    return fail(Errc::kInvalidArgument, "PFM needs a non-empty float image with 1 or 3 channels: " + path.string());
  return writeFileAtomic(path, encodePfm(image));
}

Expected<cv::Mat> readPfm(const std::filesystem::path& path) {
  auto text = readTextFile(path);
  if (!text) return std::unexpected(text.error());
  return decodePfm(*text, path.string());
}

}  // namespace pv
