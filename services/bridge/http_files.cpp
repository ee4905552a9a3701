#include "bridge/http_files.hpp"

#include <fstream>
#include <iterator>
#include <system_error>
#include <vector>

namespace flexarm::bridge {
namespace {

bool safeSegment(std::string_view s) {
  if (s.empty() || s.front() == '.') return false;  // also "." and ".."
  for (const char c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::string contentTypeOf(std::string_view file_name) {
  const std::size_t dot = file_name.rfind('.');
  if (dot == std::string_view::npos) return "";
  const std::string_view ext = file_name.substr(dot + 1);
  if (ext == "html") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "png") return "image/png";
  if (ext == "svg") return "image/svg+xml";
  if (ext == "json" || ext == "map") return "application/json";
  if (ext == "ico") return "image/x-icon";
  if (ext == "txt") return "text/plain; charset=utf-8";
  if (ext == "woff2") return "font/woff2";
  return "";
}

std::optional<HttpFile> resolveHttpTarget(std::string_view target,
                                          const std::filesystem::path& web_root,
                                          const std::filesystem::path& vendor_dir) {
  const std::size_t end = target.find_first_of("?#");
  std::string_view path = target.substr(0, end);
  if (path.empty() || path.front() != '/') return std::nullopt;
  if (path.find_first_of("%\\") != std::string_view::npos) return std::nullopt;
  if (path == "/") return HttpFile{web_root / "index.html", contentTypeOf("index.html")};
  std::vector<std::string_view> segments;
  std::size_t begin = 1;
  while (begin <= path.size()) {
    const std::size_t slash = std::min(path.find('/', begin), path.size());
    const std::string_view s = path.substr(begin, slash - begin);
    if (!safeSegment(s)) return std::nullopt;
    segments.push_back(s);
    begin = slash + 1;
  }
  const std::string type = contentTypeOf(segments.back());
  if (type.empty()) return std::nullopt;
  if (segments.front() == "vendor") {
    if (segments.size() != 2) return std::nullopt;
    return HttpFile{vendor_dir / std::string(segments[1]), type};
  }
  std::filesystem::path p = web_root;
  for (const std::string_view s : segments) p /= std::string(s);
  return HttpFile{p, type};
}

std::optional<std::string> readHttpFile(const HttpFile& file, const std::filesystem::path& root) {
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::canonical(file.path, ec);
  if (ec || !std::filesystem::is_regular_file(real, ec)) return std::nullopt;
  const std::filesystem::path real_root = std::filesystem::canonical(root, ec);
  if (ec) return std::nullopt;
  const auto mismatch = std::mismatch(real_root.begin(), real_root.end(), real.begin(), real.end());
  if (mismatch.first != real_root.end()) return std::nullopt;
  std::ifstream in(real, std::ios::binary);
  if (!in) return std::nullopt;
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace flexarm::bridge
