# volume tests: maps of synthetic scans (rendered in memory from small meshes).
sonarmap_test(volume_test
    SOURCES synthetic_scans.cpp sonar_volume_test.cpp beam_cone_test.cpp surface_fit_test.cpp
            multipath_filter_test.cpp integrator_test.cpp meshing_test.cpp shape_prior_test.cpp
    DEPS sonarmap::volume OpenVDB::openvdb TBB::tbb)
