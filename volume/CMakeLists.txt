# volume library: OpenVDB occupancy + TSDF, beam cones, multipath filter, meshing, .vdb I/O.
# OpenVDB headers stay inside block_updater.cpp, integrator.cpp, meshing.cpp and vdb_io.cpp (slow
# to compile; grids.hpp, voxel_update.hpp and block_updater.hpp are internal headers).
sonarmap_component(volume
    SOURCES volume_config.cpp beam_cone.cpp cone_window.cpp surface_fit.cpp prepared_scan.cpp
            block_classifier.cpp block_updater.cpp integrator.cpp multipath_filter.cpp shape_prior.cpp meshing.cpp
            vdb_io.cpp sonar_volume.cpp
    PUBLIC_DEPS sonarmap::core
    PRIVATE_DEPS OpenVDB::openvdb TBB::tbb ZLIB::ZLIB)
target_compile_definitions(sonarmap_volume PRIVATE SONARMAP_VERSION="${PROJECT_VERSION}")
# sqrt without the errno branch and selects without FP-trap concerns, so that the voxel
# projection loop vectorises (volume/block_updater.cpp); values are unchanged (no fast-math).
target_compile_options(sonarmap_volume PRIVATE
    $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno -fno-trapping-math>)
