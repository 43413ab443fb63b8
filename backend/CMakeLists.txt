# backend: loop detection and verification, the Ceres pose graph, depth factors.
sonarmap_component(backend
    SOURCES pose_graph.cpp surfel_icp.cpp loop_closure.cpp
    PUBLIC_DEPS sonarmap::core sonarmap::frontend Eigen3::Eigen
    PRIVATE_DEPS Ceres::ceres TBB::tbb)
