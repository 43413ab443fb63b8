# io library: dataset folder, PLY, PNG, TUM, CSV readers and writers (all writes atomic).
sonarmap_component(io
    SOURCES atomic_file.cpp text.cpp csv.cpp png.cpp
            ply_format.cpp ply_elements.cpp ply.cpp ply_writer.cpp tum.cpp
            dataset_yaml.cpp dataset.cpp dataset_writer.cpp mesh_writers.cpp
    PUBLIC_DEPS sonarmap::core
    PRIVATE_DEPS yaml-cpp PNG::PNG)
