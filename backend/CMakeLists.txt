# backend: loop detection and verification, the Ceres pose graph, depth factors.
sonarmap_component(backend
    SOURCES pose_graph.cpp
    PUBLIC_DEPS sonarmap::core Eigen3::Eigen
    PRIVATE_DEPS Ceres::ceres)
