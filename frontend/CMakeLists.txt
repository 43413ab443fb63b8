# Sonar odometry: preprocessing, local map, ICP, motion priors, depth, keyframes (issue 3).
sonarmap_component(frontend
    SOURCES adaptive_threshold.cpp config.cpp depth_leveling.cpp keyframes.cpp motion_prior.cpp odometry.cpp
            preprocess.cpp registration.cpp voxel_hash_map.cpp
    PUBLIC_DEPS sonarmap::core
    PRIVATE_DEPS TBB::tbb yaml-cpp)
