# Numbered examples; each is also a test (label examples) so CI runs them.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_link_libraries(example_${name} PRIVATE smlc_lib smlc_warnings)
  if(SMLC_BUILD_TESTS)
    add_test(NAME example_${name} COMMAND example_${name})
    set_tests_properties(example_${name} PROPERTIES LABELS examples)
  endif()
endforeach()

# The Python examples (examples/python/*.py), each a test with the module from the build tree,
# run in a folder of its own (they write nothing).
if(SMLC_BUILD_TESTS AND SMLC_BUILD_PYTHON)
  file(GLOB py_examples CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/*.py)
  foreach(src ${py_examples})
    get_filename_component(name ${src} NAME_WE)
    set(dir ${CMAKE_CURRENT_BINARY_DIR}/python_${name})
    file(MAKE_DIRECTORY ${dir})
    add_test(NAME example_python_${name} COMMAND ${Python_EXECUTABLE} ${src} WORKING_DIRECTORY ${dir})
    set_tests_properties(example_python_${name} PROPERTIES LABELS "examples;python" ENVIRONMENT
      "PYTHONPATH=${SMLC_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
