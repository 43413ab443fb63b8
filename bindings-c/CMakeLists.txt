# libsonarmap_c: the C ABI over engine::Pipeline. Only the sonarmap_* functions are exported
# (hidden visibility); components linked in statically stay hidden too (--exclude-libs).
file(STRINGS include/sonarmap/sonarmap.h version_line REGEX "#define SONARMAP_VERSION_STRING")
if(NOT version_line MATCHES "\"${PROJECT_VERSION}\"")
    message(FATAL_ERROR "sonarmap.h: SONARMAP_VERSION_STRING is not ${PROJECT_VERSION}")
endif()

add_library(sonarmap_c SHARED src/create.cpp src/engine.cpp src/mesh.cpp)
add_library(sonarmap::sonarmap_c ALIAS sonarmap_c)
target_include_directories(sonarmap_c PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sonarmap_c PRIVATE sonarmap::engine sonarmap::io)
target_compile_definitions(sonarmap_c PRIVATE SONARMAP_C_BUILDING)
set_target_properties(sonarmap_c PROPERTIES
    C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_link_options(sonarmap_c PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
sonarmap_warnings(sonarmap_c)

# Install: the header, the library (and the components it is linked against when they are
# shared libraries, as FindOpenVDB makes them), a CMake package (find_package(sonarmap) ->
# sonarmap::sonarmap_c) and a pkg-config file (sonarmap.pc). Installed libraries find each other
# through RPATH $ORIGIN.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(sonarmap_c_components sonarmap_core sonarmap_io sonarmap_frontend sonarmap_volume
                          sonarmap_backend sonarmap_engine)
set_target_properties(sonarmap_c ${sonarmap_c_components} PROPERTIES INSTALL_RPATH "$ORIGIN")
install(TARGETS sonarmap_c
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${sonarmap_c_components}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/sonarmap/sonarmap.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sonarmap)
configure_package_config_file(sonarmapConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/sonarmapConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sonarmap
    PATH_VARS CMAKE_INSTALL_LIBDIR CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sonarmapConfigVersion.cmake
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sonarmapConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sonarmapConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/sonarmap)
configure_file(sonarmap.pc.in ${CMAKE_CURRENT_BINARY_DIR}/sonarmap.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sonarmap.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
