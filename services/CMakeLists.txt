# Services: one folder per process, plus the libraries they share.
#   dds/          flexarm_dds: the only code that talks to the Fast DDS API
#   recorder_db/  flexarm_recorder_db: the recorder's SQLite run database (no DDS)

if(NOT CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

add_subdirectory(dds)
add_subdirectory(recorder_db)
add_subdirectory(node)

# Service processes, each added once its folder exists.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plant/CMakeLists.txt)
  add_subdirectory(plant)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/estimator/CMakeLists.txt)
  add_subdirectory(estimator)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/controller/CMakeLists.txt)
  add_subdirectory(controller)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/learner/CMakeLists.txt)
  add_subdirectory(learner)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/recorder/CMakeLists.txt)
  add_subdirectory(recorder)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/supervisor/CMakeLists.txt)
  add_subdirectory(supervisor)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/identifier/CMakeLists.txt)
  add_subdirectory(identifier)
endif()
