# Topic types: generated from the IDL by fastddsgen at build time, never committed.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(FLEXARM_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/flexarm.idl)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen/flexarm_idl)
set(gen_sources)
foreach(idl ${FLEXARM_IDL_FILES})
  get_filename_component(name ${idl} NAME_WE)
  set(outs
    ${gen_dir}/${name}.h ${gen_dir}/${name}.cxx
    ${gen_dir}/${name}PubSubTypes.h ${gen_dir}/${name}PubSubTypes.cxx
    ${gen_dir}/${name}TypeObject.h ${gen_dir}/${name}TypeObject.cxx)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
    COMMAND ${FASTDDSGEN} -typeobject -cs -replace -d ${gen_dir} ${idl}
    # Constructors must not re-register the type objects (see the script).
    COMMAND ${CMAKE_COMMAND} -DFILE=${gen_dir}/${name}.cxx -DNAME=${name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/strip_type_registration.cmake
    DEPENDS ${idl} ${CMAKE_CURRENT_SOURCE_DIR}/strip_type_registration.cmake
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND gen_sources ${outs})
endforeach()

# The IDL's text as a string (ilc::idlSource(), idl_source.hpp): the recorder's MCAP schemas.
set(idl_source_cpp ${gen_dir}/idl_source.cpp)
add_custom_command(
  OUTPUT ${idl_source_cpp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${CMAKE_COMMAND} -DIDL=${CMAKE_CURRENT_SOURCE_DIR}/flexarm.idl -DOUT=${idl_source_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/flexarm.idl ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  COMMENT "embedding flexarm.idl"
  VERBATIM)

add_library(flexarm_idl STATIC ${gen_sources} names.cpp ${idl_source_cpp})
# names.hpp and idl_source.hpp are included as "flexarm_idl/...", beside the generated headers.
configure_file(names.hpp ${gen_dir}/names.hpp COPYONLY)
configure_file(idl_source.hpp ${gen_dir}/idl_source.hpp COPYONLY)
target_include_directories(flexarm_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(flexarm_idl PUBLIC fastrtps fastcdr)
set_target_properties(flexarm_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Generated code is not ours to warn about.
target_include_directories(flexarm_idl PRIVATE ${gen_dir})
target_compile_options(flexarm_idl PRIVATE -w)
