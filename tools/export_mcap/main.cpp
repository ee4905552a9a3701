// flexarm-export-mcap: a run's run.db as an MCAP file (run_db_export.hpp), for runs recorded
// before the recorder wrote run.mcap itself, or with --no-mcap. `tools/lab export --run DIR
// --mcap [--out F]` runs it.
//
//   flexarm-export-mcap --run DIR [--out FILE] [--compression zstd|lz4|none] [--json]
//
// FILE defaults to DIR/run.mcap and must not exist (a recorder's own run.mcap is never
// overwritten: give --out). Prints what it wrote (--json: one JSON object, keys file,
// schema_version, messages, chunks, topics). Exit status 0, 1 when the export failed, 2 for a
// bad argument or a bad database (the message names the field and the value).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "export_mcap/run_db_export.hpp"

int main(int argc, char** argv) {
  CLI::App app{"flexarm-export-mcap: a run's run.db as MCAP (omgidl schemas, cdr messages)"};
  std::string run_dir, out, compression = "zstd";
  bool json = false;
  app.add_option("--run", run_dir, "results folder (with run.db)")->required();
  app.add_option("--out", out, "the MCAP file to write (default RUN/run.mcap; must not exist)");
  app.add_option("--compression", compression, "chunk compression: zstd, lz4 or none")
      ->capture_default_str();
  app.add_flag("--json", json, "print the result as one JSON object");
  CLI11_PARSE(app, argc, argv);

  namespace fs = std::filesystem;
  const fs::path db = fs::path(run_dir) / "run.db";
  if (out.empty()) out = (fs::path(run_dir) / "run.mcap").string();
  flexarm::recorder::McapOptions options;
  try {
    options.compression = flexarm::recorder::parseMcapCompression(compression);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-export-mcap: --compression: %s\n", e.what());
    return 2;
  }
  if (!fs::is_regular_file(db)) {
    std::fprintf(stderr, "flexarm-export-mcap: --run %s: no run.db in it\n", run_dir.c_str());
    return 2;
  }
  if (fs::exists(out)) {
    std::fprintf(stderr, "flexarm-export-mcap: --out %s exists (give another --out)\n",
                 out.c_str());
    return 2;
  }
  try {
    const flexarm::tools::McapExportResult r =
        flexarm::tools::exportRunDbToMcap(db.string(), out, options);
    if (json) {
      nlohmann::json j{{"file", out},
                       {"schema_version", r.schema_version},
                       {"messages", r.messages},
                       {"chunks", r.chunks},
                       {"topics", r.topic}};
      std::printf("%s\n", j.dump(2).c_str());
    } else {
      std::printf("%s: %llu messages in %u chunks from %s (schema %d)\n", out.c_str(),
                  static_cast<unsigned long long>(r.messages), r.chunks, db.c_str(),
                  r.schema_version);
      for (const auto& [topic, n] : r.topic)
        std::printf("  %-24s %llu\n", topic.c_str(), static_cast<unsigned long long>(n));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-export-mcap: %s\n", e.what());
    std::error_code ec;
    if (fs::exists(out)) fs::remove(out, ec);  // no half-written file left behind
    return 1;
  }
}
