# render library: shaded pictures of meshes (Embree through core's Raycaster), trajectory
# overlays, plots, PNG files (OpenCV core, imgproc, imgcodecs; kept out of the headers).
sonarmap_component(render
    SOURCES image.cpp camera.cpp mesh_renderer.cpp draw.cpp plot.cpp dive_load.cpp dive.cpp
    PUBLIC_DEPS sonarmap::core
    PRIVATE_DEPS sonarmap::io TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs)
