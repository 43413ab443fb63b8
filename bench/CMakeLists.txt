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

# Where a loop match's error comes from, on a simulated dive (docs/benchmarks.md, Session 22).
add_executable(loop_probe loop_probe.cpp)
target_link_libraries(loop_probe PRIVATE sonarmap::backend sonarmap::frontend sonarmap::io
                                         CLI11::CLI11)
sonarmap_warnings(loop_probe)

add_executable(odometry_bench odometry_bench.cpp)
target_link_libraries(odometry_bench PRIVATE sonarmap::frontend sonarmap::sim benchmark::benchmark)
sonarmap_warnings(odometry_bench)

# The benchmark harness behind `sonarmap bench` (issue 8): one executable next to `sonarmap`,
# so that the peers below never link into the command line. Each peer adapter is its own file
# in peers/, compiled only when its package is found; their find_package calls stay in this
# folder (Open3D and PCL bring their own Eigen, Boost, FLANN and VTK finders).
option(SONARMAP_BENCH_OCTOMAP "Benchmark peer: OctoMap (liboctomap-dev)" ON)
option(SONARMAP_BENCH_OPEN3D "Benchmark peers: Open3D TSDF and ICP (libopen3d-dev)" ON)
option(SONARMAP_BENCH_PCL "Benchmark peer: PCL ICP (libpcl-dev)" ON)
add_executable(sonarmap_bench
    sonarmap_bench.cpp harness/suite.cpp harness/datasets.cpp harness/run_one.cpp
    harness/children.cpp harness/machine.cpp harness/report.cpp harness/check.cpp
    peers/registry.cpp ${PROJECT_SOURCE_DIR}/engine/cli/progress.cpp)
target_include_directories(sonarmap_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sonarmap_bench PRIVATE SONARMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  SONARMAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(sonarmap_bench PRIVATE sonarmap::engine sonarmap::sim sonarmap::render
                                             sonarmap::io CLI11::CLI11 nlohmann_json::nlohmann_json)
sonarmap_warnings(sonarmap_bench)
install(TARGETS sonarmap_bench RUNTIME DESTINATION bin)

# A peer is a static library compiled with the package's own flags, linked into the harness.
function(sonarmap_bench_peer name define)
    add_library(sonarmap_bench_${name} STATIC ${ARGN})
    target_include_directories(sonarmap_bench_${name} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(sonarmap_bench_${name} PRIVATE sonarmap::core)
    target_link_libraries(sonarmap_bench PRIVATE sonarmap_bench_${name})
    target_compile_definitions(sonarmap_bench PRIVATE ${define}=1)
    target_compile_definitions(sonarmap_bench_${name} PRIVATE ${define}=1)
endfunction()

if(SONARMAP_BENCH_OCTOMAP AND octomap_FOUND)
    sonarmap_bench_peer(octomap SONARMAP_HAVE_OCTOMAP peers/octomap_peer.cpp)
    target_include_directories(sonarmap_bench_octomap SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
    target_link_libraries(sonarmap_bench_octomap PRIVATE ${OCTOMAP_LIBRARIES})
    target_compile_definitions(sonarmap_bench_octomap PRIVATE
                               SONARMAP_OCTOMAP_VERSION="${octomap_VERSION}")
    message(STATUS "sonarmap_bench: OctoMap ${octomap_VERSION} peer")
else()
    message(STATUS "sonarmap_bench: no OctoMap peer (liboctomap-dev not found or option off)")
endif()

if(SONARMAP_BENCH_OPEN3D)
    find_package(Open3D CONFIG QUIET)
endif()
if(SONARMAP_BENCH_OPEN3D AND Open3D_FOUND)
    sonarmap_bench_peer(open3d SONARMAP_HAVE_OPEN3D peers/open3d_tsdf_peer.cpp
                        peers/open3d_icp_peer.cpp)
    target_link_libraries(sonarmap_bench_open3d PRIVATE Open3D::Open3D)
    target_compile_definitions(sonarmap_bench_open3d PRIVATE
                               SONARMAP_OPEN3D_VERSION="${Open3D_VERSION}")
    message(STATUS "sonarmap_bench: Open3D ${Open3D_VERSION} peers")
else()
    message(STATUS "sonarmap_bench: no Open3D peers (libopen3d-dev not found or option off)")
endif()

if(SONARMAP_BENCH_PCL)
    find_package(PCL QUIET COMPONENTS common kdtree registration)
endif()
if(SONARMAP_BENCH_PCL AND PCL_FOUND)
    sonarmap_bench_peer(pcl SONARMAP_HAVE_PCL peers/pcl_icp_peer.cpp)
    target_include_directories(sonarmap_bench_pcl SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_compile_definitions(sonarmap_bench_pcl PRIVATE ${PCL_DEFINITIONS})
    target_link_libraries(sonarmap_bench_pcl PRIVATE ${PCL_LIBRARIES})
    message(STATUS "sonarmap_bench: PCL ${PCL_VERSION} peer")
else()
    message(STATUS "sonarmap_bench: no PCL peer (libpcl-dev not found or option off)")
endif()

# odometry_probe: one registration from the truth against a map built at the truth, scan by scan
# (a measurement tool; docs/benchmarks.md, "Session 30").
add_executable(odometry_probe odometry_probe.cpp)
target_link_libraries(odometry_probe PRIVATE sonarmap::frontend sonarmap::io CLI11::CLI11)
sonarmap_warnings(odometry_probe)
