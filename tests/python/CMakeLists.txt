# The Python module and its examples, run with Debian's /usr/bin/python3 on build/python.
set(_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "OMP_NUM_THREADS=2" "MPLBACKEND=Agg")
add_test(NAME python_module COMMAND ${Python_EXECUTABLE} -m unittest -v test_module
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME python_problems COMMAND ${Python_EXECUTABLE} -m unittest -v test_problems
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME python_example_nu_sweep
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/nu_sweep.py
                 ${CMAKE_CURRENT_BINARY_DIR}/nu_sweep 4x1x1)
add_test(NAME python_example_shear_beam
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/shear_beam_errors.py
                 ${CMAKE_CURRENT_BINARY_DIR}/shear_beam --quick)
set_tests_properties(python_module python_problems python_example_nu_sweep
                     python_example_shear_beam PROPERTIES
                     ENVIRONMENT "${_env}" LABELS dealii TIMEOUT 600)
