# flexarm_protocol: the trial protocol shared by every service, free of DDS: which attempt a
# message belongs to (TrialFollower), the one Rejection type and the well-formedness checks
# of the trial records (record_checks).
add_library(flexarm_protocol STATIC trial_follower.cpp record_checks.cpp trial_control.cpp
  plant_ids.cpp plant_ownership.cpp)
target_include_directories(flexarm_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_protocol PUBLIC flexarm_idl PRIVATE flexarm_warnings)
