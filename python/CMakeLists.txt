# The Python module `satdem` (docs/PYTHON.md): pybind11 and numpy from Debian (pybind11-dev,
# python3-numpy). Built into build/python (PYTHONPATH=build/python) and installed into
# SATDEM_PYTHON_INSTALL_DIR under the prefix.
if(SATDEM_SANITIZE)
  # an ASan runtime cannot be loaded into a Python interpreter that was not started with it
  message(STATUS "satdem: no Python module in a sanitizer build")
  return()
endif()
# Debian's interpreter (whose numpy and pytest are Debian's), or the one SATDEM_PYTHON names: the
# first python3 on PATH may be another one that does not see Debian's modules
if(NOT DEFINED Python3_EXECUTABLE)
  if(DEFINED ENV{SATDEM_PYTHON})
    set(Python3_EXECUTABLE "$ENV{SATDEM_PYTHON}")
  elseif(EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "satdem: no Python module (needs python3-dev and pybind11-dev)")
  return()
endif()

# the static layers it links are position-independent (satdem_layer in the top CMakeLists.txt)
# NO_EXTRAS: no link-time optimisation (the layers are not built with it), no stripping
pybind11_add_module(satdem_python MODULE NO_EXTRAS satdem_module.cpp)
target_link_libraries(satdem_python PRIVATE satdem_run)
set_target_properties(satdem_python PROPERTIES OUTPUT_NAME satdem LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)

# Debian's python3 reads PREFIX/lib/python3/dist-packages for /usr and /usr/local
set(SATDEM_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "where `cmake --install` puts the Python module, relative to the prefix")
install(TARGETS satdem_python LIBRARY DESTINATION ${SATDEM_PYTHON_INSTALL_DIR})

if(BUILD_TESTING OR NOT DEFINED BUILD_TESTING)
  # pytest from Debian (python3-pytest); SATDEM_PYTHON may name another interpreter
  add_test(NAME Python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(Python.pytest PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;SATDEM_BINARY=$<TARGET_FILE:satdem>;SATDEM_SAMPLE_CACHE=${CMAKE_BINARY_DIR}/sample-cache;OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
endif()
