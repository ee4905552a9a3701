#pragma once
// The text of idl/flexarm.idl, embedded at build time (idl/embed_idl.cmake): the schema of
// every topic type for tools that describe the types to others, e.g. the recorder's run.mcap
// (schema encoding omgidl). The file has no preprocessor directives, so it stands alone.
#include <string_view>

namespace ilc {

// The whole file, byte for byte. Never throws.
std::string_view idlSource() noexcept;

}  // namespace ilc
