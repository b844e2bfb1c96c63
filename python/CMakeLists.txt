# The Python module `mssfem` (pybind11, Debian's /usr/bin/python3): build/python/mssfem/, import
# it with PYTHONPATH=build/python.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)
set(_pkg ${CMAKE_BINARY_DIR}/python/mssfem)
# NO_EXTRAS: no -flto (a serial LTO link of every static library costs minutes) and no strip.
pybind11_add_module(mssfem_python NO_EXTRAS src/module.cpp src/bind_problem.cpp src/bind_dynamics.cpp)
set_target_properties(mssfem_python PROPERTIES OUTPUT_NAME _mssfem LIBRARY_OUTPUT_DIRECTORY ${_pkg})
target_link_libraries(mssfem_python PRIVATE mssfem::cli mssfem::experiments mssfem::registry
                                            mssfem::fem_reference mssfem::options)
# The pure-Python part: copied at configure time; CMake reconfigures when it changes.
configure_file(mssfem/__init__.py ${_pkg}/__init__.py COPYONLY)
