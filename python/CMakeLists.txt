# The Python module `rmarl` (pybind11): built when Debian's pybind11-dev, python3-dev and
# python3-numpy are present (scripts/setup.sh installs them), else skipped with a message.
# The package lands in BUILD/python/rmarl (the extension _rmarl and the .py files), so
#   PYTHONPATH=build/python /usr/bin/python3 -c "import rmarl"
# works from the build tree. Debian's python3 is used (not another python3 on PATH): the
# extension is built against its headers.
if(EXISTS /usr/bin/python3 AND NOT DEFINED PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found: the Python module rmarl is not built (install pybind11-dev)")
  return()
endif()
execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import numpy" RESULT_VARIABLE RMARL_NO_NUMPY
                OUTPUT_QUIET ERROR_QUIET)
if(RMARL_NO_NUMPY)
  message(STATUS "numpy not found for ${PYTHON_EXECUTABLE}: the Python module is not built")
  return()
endif()

set(RMARL_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/rmarl)
pybind11_add_module(_rmarl src/module.cc src/actor_binding.cc)
target_link_libraries(_rmarl PRIVATE rmarl_envs rmarl_eval rmarl_models rmarl_actor)
set_target_properties(_rmarl PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${RMARL_PYTHON_DIR})
# The pure-Python part, copied next to the extension at build time.
file(GLOB RMARL_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rmarl/*.py)
add_custom_target(rmarl_python_files ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${RMARL_PYTHON_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${RMARL_PY_SOURCES} ${RMARL_PYTHON_DIR}/
  DEPENDS ${RMARL_PY_SOURCES})
add_dependencies(_rmarl rmarl_python_files)
set(RMARL_PYTHON_BUILT ON PARENT_SCOPE)
