#include "common/files.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pv {
namespace fs = std::filesystem;

Expected<std::string> readTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(Errc::kNotFound, "cannot open " + path.string() + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return fail(Errc::kIo, "cannot read " + path.string());
  return ss.str();
}

Expected<void> writeFileAtomic(const fs::path& path, std::string_view bytes) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::random_device rd;
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp" + std::to_string(rd()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return fail(Errc::kIo, "cannot create " + tmp.string() + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      return fail(Errc::kIo, "cannot write " + path.string() + ": " + why);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    return fail(Errc::kIo, "cannot flush " + path.string() + ": " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    return fail(Errc::kIo, "cannot rename onto " + path.string() + ": " + why);
  }
  return {};
}

Expected<void> writeImageAtomic(const fs::path& path, const cv::Mat& image) {
  if (image.empty()) return fail(Errc::kInvalidArgument, "empty image for " + path.string());
  std::vector<uchar> buf;
  const std::string ext = path.has_extension() ? path.extension().string() : ".png";
  try {
    if (!cv::imencode(ext, image, buf))
      return fail(Errc::kIo, "cannot encode " + path.string());
  } catch (const cv::Exception& e) {
    return fail(Errc::kIo, "cannot encode " + path.string() + ": " + e.what());
  }
  return writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

Expected<cv::Mat> readImage(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return fail(Errc::kNotFound, "image not found: " + path.string());
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) return fail(Errc::kParse, "not a readable image: " + path.string());
  return img;
}

Expected<cv::Mat> readMonoImage(const fs::path& path) {
  auto img = readImage(path);
  if (!img) return img;
  cv::Mat m = *img;
  if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  else if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
  if (m.depth() != CV_8U && m.depth() != CV_16U)
    return fail(Errc::kParse, path.string() + ": only 8- or 16-bit images are supported");
  return m;
}

}  // namespace pv
