# flexarm_dds: participant, typed writers and readers, topic names and QoS profile names.
# The only library that includes Fast DDS headers; services use it and never call Fast DDS
# directly. QoS lives in deploy/profiles/flexarm.xml and is selected by profile name.
add_library(flexarm_dds STATIC
  cdr_payload.cpp
  idl_types.cpp
  match_count.cpp
  notifier.cpp
  participant.cpp
  participant_id.cpp
  reader.cpp
  security.cpp
  thread_id_cache.cpp
  topics.cpp
  writer.cpp)
target_include_directories(flexarm_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_dds
  PUBLIC flexarm_idl fastrtps spdlog::spdlog Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE flexarm_warnings OpenSSL::Crypto)
target_compile_features(flexarm_dds PUBLIC cxx_std_17)
