# Writes a C++ source that holds the text of an IDL file, so that a process can hand its types'
# IDL to others (the recorder's run.mcap schemas) without the source tree at run time.
#
#   cmake -DIDL=<file.idl> -DOUT=<out.cpp> -P embed_idl.cmake
file(READ "${IDL}" text)
set(delimiter "flexarm_idl")
string(FIND "${text}" ")${delimiter}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IDL} contains )${delimiter}\", the raw string's delimiter")
endif()
file(WRITE "${OUT}" "// Generated from ${IDL} by idl/embed_idl.cmake: do not edit.\n"
  "#include \"flexarm_idl/idl_source.hpp\"\n\n"
  "namespace ilc {\n\n"
  "std::string_view idlSource() noexcept {\n"
  "  static constexpr char kText[] = R\"${delimiter}(${text})${delimiter}\";\n"
  "  return std::string_view(kText, sizeof kText - 1);\n"
  "}\n\n"
  "}  // namespace ilc\n")
