# flexarm-supervisor: sequences the experiment of one plant (trials, repeats, the end).
# flexarm_supervisor_core holds the DDS-free logic so that tests can link it.
flexarm_service(supervisor CORE supervisor_core.cpp NODE supervisor_node.cpp)
