# import pointmaml: a pybind11 module (python/*.cpp) over the static libraries, for Debian's
# /usr/bin/python3, put with its pure-Python layer (python/pointmaml/*.py) into build/python/pointmaml,
# and its tests (tests/python/test_*.py, plain unittest) registered with ctest.
# A shared module links the static libraries: their code must be position independent.
set_target_properties(pointmaml_base PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(NOT POINTMAML_TORCH)
  message(STATUS "pointmaml: no Python module without LibTorch (POINTMAML_TORCH=OFF)")
  return()
endif()
set_target_properties(pointmaml PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the interpreter the module is built for and tested with")
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)  # pybind11-dev (scripts/install-deps.sh)

set(PM_PY_OUT ${CMAKE_BINARY_DIR}/python/pointmaml)
file(GLOB PM_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/*.cpp)
# NO_EXTRAS: no LTO (the static libraries are not built for it) and no strip.
pybind11_add_module(pointmaml_python MODULE NO_EXTRAS ${PM_PY_SOURCES})
set_target_properties(pointmaml_python PROPERTIES OUTPUT_NAME _pointmaml LIBRARY_OUTPUT_DIRECTORY ${PM_PY_OUT}
                                                  CXX_VISIBILITY_PRESET hidden)
target_link_libraries(pointmaml_python PRIVATE pointmaml)
target_compile_options(pointmaml_python PRIVATE ${PM_WARNINGS})

# The pure-Python layer (torch conversions, the package's __init__) beside the module.
file(GLOB PM_PY_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/pointmaml/*.py)
set(PM_PY_COPIES)
foreach(f ${PM_PY_FILES})
  get_filename_component(_name ${f} NAME)
  add_custom_command(OUTPUT ${PM_PY_OUT}/${_name} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${PM_PY_OUT}/${_name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND PM_PY_COPIES ${PM_PY_OUT}/${_name})
endforeach()
# The formats module beside the Python module too (core/formats_module.h looks beside the shared
# object that holds its loader), so that a copied build/python finds it.
if(TARGET pointmaml_formats)
  add_custom_command(OUTPUT ${PM_PY_OUT}/libpointmaml_formats.so
                     COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:pointmaml_formats> ${PM_PY_OUT}/libpointmaml_formats.so
                     DEPENDS pointmaml_formats VERBATIM)
  list(APPEND PM_PY_COPIES ${PM_PY_OUT}/libpointmaml_formats.so)
endif()
add_custom_target(pointmaml_python_files ALL DEPENDS ${PM_PY_COPIES})
add_dependencies(pointmaml_python pointmaml_python_files)

if(POINTMAML_TESTS)
  # Each file one ctest test; they make their data with the CLI (pointmaml) in a temp folder.
  file(GLOB PM_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/python/test_*.py)
  foreach(t ${PM_PY_TESTS})
    get_filename_component(_name ${t} NAME_WE)
    add_test(NAME python.${_name} COMMAND ${Python_EXECUTABLE} -m unittest -v ${_name}
             WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/python)
    set_tests_properties(python.${_name} PROPERTIES TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;PM_CLI=$<TARGET_FILE:pointmaml_main>;PM_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  endforeach()
endif()
