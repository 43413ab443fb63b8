sonarmap_component(core
    SOURCES status.cpp isolated.cpp sensor_model.cpp scan.cpp trajectory.cpp triangle_mesh.cpp raycaster.cpp
    PUBLIC_DEPS Eigen3::Eigen
    PRIVATE_DEPS embree TBB::tbb)
