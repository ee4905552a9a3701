#pragma once
// What an HTTP GET on the bridge's port serves: `/` is <web root>/index.html, `/<path>` a
// file under the web root, `/vendor/<file>` a file of the vendor folder (uPlot's dist/).
// No I/O in resolveHttpTarget(); readHttpFile() reads the file it names.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace flexarm::bridge {

struct HttpFile {
  std::filesystem::path path;
  std::string content_type;  // e.g. "text/html; charset=utf-8"
};

// The Content-Type of a file name by its extension (.html, .js, .mjs, .css, .png, .svg,
// .json, .map, .ico, .txt, .woff2), or "" for any other. Never throws but std::bad_alloc.
std::string contentTypeOf(std::string_view file_name);

// The file a request target names, or nullopt (answered 404). The query ("?...") and
// fragment are ignored. Refused: a target not starting with '/', any '%' (no percent-decoding,
// so no encoded "..") or '\\', an empty segment ("//"), a segment that is "." or ".." or
// begins with '.', a segment with a character other than [A-Za-z0-9._-], and a file without a
// known content type. `/vendor/...` must name one file directly in `vendor_dir`.
// Never throws but std::bad_alloc.
std::optional<HttpFile> resolveHttpTarget(std::string_view target,
                                          const std::filesystem::path& web_root,
                                          const std::filesystem::path& vendor_dir);

// The contents of `file` when it is a regular file whose real path (symbolic links resolved)
// lies inside the real path of `root`; nullopt otherwise (missing, a directory, outside).
// Never throws but std::bad_alloc.
std::optional<std::string> readHttpFile(const HttpFile& file, const std::filesystem::path& root);

}  // namespace flexarm::bridge
