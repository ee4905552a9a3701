# flexarm-estimator: live and per-trial arm-angle estimates for one plant.
# flexarm_estimator_core holds the DDS-free logic so that tests can link it.
flexarm_service(estimator CORE estimator_core.cpp NODE estimator_node.cpp)
