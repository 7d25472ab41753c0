# Build for the Python that Blender runs (Debian's Blender uses /usr/bin/python3).
find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(polypipe_native module.cpp)
target_link_libraries(polypipe_native PRIVATE polypipe_core)
