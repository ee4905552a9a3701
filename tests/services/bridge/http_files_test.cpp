// The bridge's HTTP paths: the web root, the vendor folder, content types, and no way out of
// either (traversal, encoded dots, hidden files, symbolic links).
#include "bridge/http_files.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;
using flexarm::bridge::resolveHttpTarget;

const fs::path kWeb = "/srv/web";
const fs::path kVendor = "/srv/npm/node_modules/uplot/dist";

TEST(BridgeHttpFiles, RootIsIndexHtmlAndFilesAreUnderTheWebRoot) {
  auto f = resolveHttpTarget("/", kWeb, kVendor);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, kWeb / "index.html");
  EXPECT_EQ(f->content_type, "text/html; charset=utf-8");
  f = resolveHttpTarget("/app.js?v=3#x", kWeb, kVendor);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, kWeb / "app.js");
  EXPECT_EQ(f->content_type, "text/javascript; charset=utf-8");
  f = resolveHttpTarget("/css/page.css", kWeb, kVendor);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, kWeb / "css" / "page.css");
  EXPECT_EQ(f->content_type, "text/css; charset=utf-8");
  EXPECT_EQ(resolveHttpTarget("/fig_3.png", kWeb, kVendor)->content_type, "image/png");
  EXPECT_EQ(resolveHttpTarget("/?x=1", kWeb, kVendor)->path, kWeb / "index.html");
}

TEST(BridgeHttpFiles, VendorNamesOneFileOfUplotsDist) {
  auto f = resolveHttpTarget("/vendor/uPlot.iife.min.js", kWeb, kVendor);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, kVendor / "uPlot.iife.min.js");
  EXPECT_EQ(f->content_type, "text/javascript; charset=utf-8");
  f = resolveHttpTarget("/vendor/uPlot.min.css", kWeb, kVendor);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->content_type, "text/css; charset=utf-8");
  EXPECT_FALSE(resolveHttpTarget("/vendor/sub/x.js", kWeb, kVendor));
  EXPECT_FALSE(resolveHttpTarget("/vendor/", kWeb, kVendor));
}

TEST(BridgeHttpFiles, TraversalAndOddTargetsAreRefused) {
  for (const char* t : {"/../etc/passwd",
                        "/..",
                        "/a/../../x.html",
                        "/./index.html",
                        "/%2e%2e/x.html",
                        "/..%2findex.html",
                        "/vendor/../../../etc/x.js",
                        "/vendor/..",
                        "//etc/x.html",
                        "/a//b.html",
                        "/.hidden.html",
                        "/x\\..\\y.html",
                        "index.html",
                        "",
                        "/a b.html",
                        "/index.html/",
                        "/\xc3\xa9.html",
                        "/passwd",
                        "/app.exe",
                        "/Makefile"}) {
    EXPECT_FALSE(resolveHttpTarget(t, kWeb, kVendor)) << t;
  }
}

TEST(BridgeHttpFiles, ContentTypes) {
  EXPECT_EQ(flexarm::bridge::contentTypeOf("a.html"), "text/html; charset=utf-8");
  EXPECT_EQ(flexarm::bridge::contentTypeOf("a.mjs"), "text/javascript; charset=utf-8");
  EXPECT_EQ(flexarm::bridge::contentTypeOf("a.json"), "application/json");
  EXPECT_EQ(flexarm::bridge::contentTypeOf("a.svg"), "image/svg+xml");
  EXPECT_EQ(flexarm::bridge::contentTypeOf("a.sh"), "");
  EXPECT_EQ(flexarm::bridge::contentTypeOf("html"), "");
}

TEST(BridgeHttpFiles, ReadsRegularFilesInsideTheRootOnly) {
  const fs::path dir = fs::path(::testing::TempDir()) / "flexarm_bridge_http";
  fs::remove_all(dir);
  fs::create_directories(dir / "web" / "sub");
  fs::create_directories(dir / "outside");
  std::ofstream(dir / "web" / "index.html") << "<p>hi</p>";
  std::ofstream(dir / "outside" / "secret.html") << "secret";
  fs::create_symlink(dir / "outside" / "secret.html", dir / "web" / "link.html");
  const fs::path web = dir / "web";
  const auto index = resolveHttpTarget("/", web, dir / "vendor");
  ASSERT_TRUE(index);
  EXPECT_EQ(flexarm::bridge::readHttpFile(*index, web).value_or("?"), "<p>hi</p>");
  const auto missing = resolveHttpTarget("/nothing.html", web, dir / "vendor");
  ASSERT_TRUE(missing);
  EXPECT_FALSE(flexarm::bridge::readHttpFile(*missing, web));
  const auto link = resolveHttpTarget("/link.html", web, dir / "vendor");
  ASSERT_TRUE(link);
  EXPECT_FALSE(flexarm::bridge::readHttpFile(*link, web)) << "a link out of the web root";
  fs::create_directories(web / "d.html");
  EXPECT_FALSE(flexarm::bridge::readHttpFile({web / "d.html", "text/html"}, web)) << "a directory";
  fs::remove_all(dir);
}

}  // namespace
