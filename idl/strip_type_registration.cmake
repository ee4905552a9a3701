# Removes the call to register<Name>Types() that fastddsgen 2.3 (-typeobject) puts into every
# default constructor of the generated types. That call fills the process-wide TypeObjectFactory
# again on each construction: some 60 heap allocations and the factory's global mutex per
# SensorSample or ActuatorCommand, on the loop path of every service (measured: README, "Real
# time"). The type objects are registered once per process instead, by
# dds::register_idl_type_objects() before the first participant exists.
#
#   cmake -DFILE=<gen_dir>/<name>.cxx -DNAME=<name> -P strip_type_registration.cmake
file(READ "${FILE}" text)
string(REPLACE "    // Just to register all known types\n    register${NAME}Types();\n" "" stripped
  "${text}")
if(stripped STREQUAL text)
  message(FATAL_ERROR "${FILE}: no register${NAME}Types() call found in the constructors "
    "(has the fastddsgen output changed?)")
endif()
file(WRITE "${FILE}" "${stripped}")
