# docs/architecture.md's diagram and table of folders against the link graph CMake has.
add_test(NAME architecture_diagram
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.py
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/architecture/links.txt)
set_tests_properties(architecture_diagram PROPERTIES LABELS unit)
# No function in experiments/ over 80 lines, none elsewhere over 120 (universal-ctags).
add_test(NAME architecture_function_lengths
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/function-lengths --check --top 5
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(architecture_function_lengths PROPERTIES LABELS unit)
