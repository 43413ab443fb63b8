# Google Benchmark programs (measurements, never run as tests).
add_executable(raycaster_bench raycaster_bench.cpp)
target_link_libraries(raycaster_bench PRIVATE sonarmap::sim benchmark::benchmark)
sonarmap_warnings(raycaster_bench)
