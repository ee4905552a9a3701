// libFuzzer target: parseIdentificationCsv on arbitrary bytes. It must return a record or
// throw DataError whose message is "<source>:<line>: <reason>" with a non-empty reason and a
// line within the input; anything else (a crash, a hang, another exception) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "identification/io_data.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  try {
    (void)flexarm::parseIdentificationCsv(in, "fuzz.csv");
  } catch (const flexarm::DataError& e) {
    const std::string what = e.what();
    const std::string prefix = "fuzz.csv:" + std::to_string(e.line()) + ": ";
    std::size_t lines = 1;
    for (char c : text) lines += c == '\n' ? 1 : 0;
    if (e.reason().empty() || what.rfind(prefix, 0) != 0 || e.line() < 0 ||
        static_cast<std::size_t>(e.line()) > lines) {
      std::fprintf(stderr, "DataError that does not say where or why: line %d, '%s'\n", e.line(),
                   what.c_str());
      std::abort();
    }
  }
  return 0;
}
