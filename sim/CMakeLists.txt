# sim library: scenes, materials, ground-truth motion, the sonar's beam/echo model, the
# navigation sensors and `simulate` (which writes a dataset through io).
sonarmap_component(sim
    SOURCES materials.cpp noise.cpp mesh_builder.cpp motion.cpp scene.cpp
            scenes/cave_loop.cpp scenes/cavern.cpp scenes/pier.cpp scenes/container.cpp
            sonar_simulator.cpp navigation_sim.cpp simulate.cpp
    PUBLIC_DEPS sonarmap::core sonarmap::io
    PRIVATE_DEPS TBB::tbb)
