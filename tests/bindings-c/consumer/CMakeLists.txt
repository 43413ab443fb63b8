# A project outside sonarmap: the C example built against an installed prefix with
# find_package(sonarmap) (tests/bindings-c: bindings_c.installed_example).
cmake_minimum_required(VERSION 3.22)
project(sonarmap_consumer LANGUAGES C)
find_package(sonarmap 0.1 REQUIRED)
find_package(PNG REQUIRED)
add_executable(stream_dataset ${EXAMPLE_SOURCE})
set_target_properties(stream_dataset PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON)
target_compile_options(stream_dataset PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(stream_dataset PRIVATE sonarmap::sonarmap_c PNG::PNG m)
