# Google Benchmark programs (measurements, never run as tests).
add_executable(raycaster_bench raycaster_bench.cpp)
target_link_libraries(raycaster_bench PRIVATE sonarmap::sim benchmark::benchmark)
sonarmap_warnings(raycaster_bench)

# Sonar volume vs thin-ray baselines and OctoMap (liboctomap-dev, optional).
find_package(octomap CONFIG QUIET)
add_executable(volume_bench volume_bench.cpp)
target_link_libraries(volume_bench PRIVATE sonarmap::volume sonarmap::io TBB::tbb
                                           benchmark::benchmark)
target_compile_definitions(volume_bench PRIVATE SONARMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(octomap_FOUND)
    target_include_directories(volume_bench SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
    target_link_libraries(volume_bench PRIVATE ${OCTOMAP_LIBRARIES})
    target_compile_definitions(volume_bench PRIVATE SONARMAP_HAVE_OCTOMAP=1)
endif()
sonarmap_warnings(volume_bench)

add_executable(odometry_bench odometry_bench.cpp)
target_link_libraries(odometry_bench PRIVATE sonarmap::frontend sonarmap::sim benchmark::benchmark)
sonarmap_warnings(odometry_bench)
