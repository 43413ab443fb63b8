add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(volume)
add_subdirectory(frontend)
add_subdirectory(backend)

# Code style is part of the suite: clang-format (Google base, 4 spaces, 100 columns).
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
    add_test(NAME style.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)
else()
    message(WARNING "clang-format not found: the style test is not registered")
endif()
