# render tests: cameras, the ray-cast mesh renderer, overlays, plots, PNG files and the dive
# pictures, on small hand-made meshes (fast).
sonarmap_test(render_test
    SOURCES image_test.cpp camera_test.cpp mesh_renderer_test.cpp draw_test.cpp dive_test.cpp
            ../io/test_util.cpp
    DEPS sonarmap::render sonarmap::io)
