# volume library: OpenVDB occupancy + TSDF, beam cones, multipath filter, meshing, .vdb I/O.
# OpenVDB headers stay inside integrator.cpp, meshing.cpp and vdb_io.cpp (slow to compile).
sonarmap_component(volume
    SOURCES volume_config.cpp beam_cone.cpp prepared_scan.cpp integrator.cpp
            multipath_filter.cpp meshing.cpp vdb_io.cpp sonar_volume.cpp
    PUBLIC_DEPS sonarmap::core
    PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
target_compile_definitions(sonarmap_volume PRIVATE SONARMAP_VERSION="${PROJECT_VERSION}")
