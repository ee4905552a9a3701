# flexarm-controller: LQG feedback + ILC feed-forward for one plant.
# flexarm_controller_core holds the DDS-free logic so that tests can link it.
flexarm_service(controller CORE controller_core.cpp NODE controller_node.cpp)
