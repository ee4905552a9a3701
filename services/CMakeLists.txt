# Services: one folder per process, plus the libraries they share.
#   dds/          flexarm_dds: the only code that talks to the Fast DDS API
#   recorder_db/  flexarm_recorder_db: the recorder's SQLite run database (no DDS)
#   protocol/     flexarm_protocol: attempts (TrialFollower), Rejection, record checks (no DDS)

if(NOT CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

add_subdirectory(dds)
add_subdirectory(recorder_db)
add_subdirectory(protocol)
add_subdirectory(node)

# flexarm_service(NAME CORE sources... NODE sources...): a service's DDS-free core library
# flexarm_<NAME>_core (the tests link it) and its process flexarm-<NAME> (main.cpp and the node
# that wires the core to DDS).
function(flexarm_service NAME)
  cmake_parse_arguments(S "" "" "CORE;NODE" ${ARGN})
  add_library(flexarm_${NAME}_core STATIC ${S_CORE})
  target_include_directories(flexarm_${NAME}_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
  target_link_libraries(flexarm_${NAME}_core
    PUBLIC flexarm_common flexarm_idl flexarm_protocol
    PRIVATE flexarm_warnings)
  add_executable(flexarm-${NAME} main.cpp ${S_NODE})
  target_link_libraries(flexarm-${NAME} PRIVATE flexarm_${NAME}_core flexarm_node flexarm_warnings)
endfunction()

# Service processes, one folder each.
foreach(service plant estimator controller learner recorder supervisor identifier)
  add_subdirectory(${service})
endforeach()

# flexarm-bridge: not a loop service; every topic to Foxglove WebSocket clients and a browser.
add_subdirectory(bridge)
