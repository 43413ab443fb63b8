# Examples of the C API: examples/c (C11, built here) and examples/python (ctypes, run by the
# tests in tests/bindings-c).
add_executable(sonarmap_example_c c/stream_dataset.c)
set_target_properties(sonarmap_example_c PROPERTIES
    OUTPUT_NAME stream_dataset C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(sonarmap_example_c PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(sonarmap_example_c PRIVATE sonarmap::sonarmap_c PNG::PNG m)
