# OpenCV core, imgproc and imgcodecs (the renderer draws and writes PNGs with them).
#
# OpenCV's own package config comes first when it is installed. Debian ships that config only in
# the libopencv-dev meta package (which pulls two dozen more modules: dnn, contrib, viz, ...),
# not in libopencv-core-dev / libopencv-imgproc-dev / libopencv-imgcodecs-dev, which are all the
# renderer needs (scripts/install-deps.sh). Without the config, the headers and the three
# libraries are found directly and given the same target names (opencv_core, ...).
find_package(OpenCV 4 QUIET CONFIG COMPONENTS core imgproc imgcodecs)
if(OpenCV_FOUND)
    message(STATUS "OpenCV ${OpenCV_VERSION}: package config")
    return()
endif()

find_path(SONARMAP_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
# cvconfig.h lives in the multiarch include folder on Debian.
find_path(SONARMAP_OPENCV_ARCH_INCLUDE_DIR opencv2/cvconfig.h PATH_SUFFIXES opencv4
          PATHS /usr/include/${CMAKE_LIBRARY_ARCHITECTURE})
set(_sonarmap_opencv_missing)
if(NOT SONARMAP_OPENCV_INCLUDE_DIR)
    list(APPEND _sonarmap_opencv_missing "opencv2/core.hpp")
endif()
foreach(_component core imgproc imgcodecs)
    find_library(SONARMAP_OPENCV_${_component}_LIBRARY opencv_${_component})
    if(NOT SONARMAP_OPENCV_${_component}_LIBRARY)
        list(APPEND _sonarmap_opencv_missing "libopencv_${_component}")
    endif()
endforeach()
if(_sonarmap_opencv_missing)
    message(FATAL_ERROR "OpenCV not found (missing: ${_sonarmap_opencv_missing}); install "
                        "libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev "
                        "(scripts/install-deps.sh)")
endif()

set(_sonarmap_opencv_includes ${SONARMAP_OPENCV_INCLUDE_DIR})
if(SONARMAP_OPENCV_ARCH_INCLUDE_DIR)
    list(APPEND _sonarmap_opencv_includes ${SONARMAP_OPENCV_ARCH_INCLUDE_DIR})
endif()
set(_sonarmap_opencv_deps_core)
set(_sonarmap_opencv_deps_imgproc opencv_core)
set(_sonarmap_opencv_deps_imgcodecs opencv_core opencv_imgproc)
foreach(_component core imgproc imgcodecs)
    if(NOT TARGET opencv_${_component})
        add_library(opencv_${_component} UNKNOWN IMPORTED)
        set_target_properties(opencv_${_component} PROPERTIES
            IMPORTED_LOCATION ${SONARMAP_OPENCV_${_component}_LIBRARY}
            INTERFACE_INCLUDE_DIRECTORIES "${_sonarmap_opencv_includes}"
            INTERFACE_LINK_LIBRARIES "${_sonarmap_opencv_deps_${_component}}")
    endif()
endforeach()
set(OpenCV_FOUND TRUE)
set(OpenCV_LIBS opencv_core opencv_imgproc opencv_imgcodecs)
message(STATUS "OpenCV: ${SONARMAP_OPENCV_core_LIBRARY} (no package config; headers and "
               "libraries found directly)")
