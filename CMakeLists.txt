cmake_minimum_required(VERSION 3.18)
project(pointmaml VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(POINTMAML_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(POINTMAML_WERROR "Treat warnings as errors on pointmaml's own targets" ON)
option(POINTMAML_TESTS "Build the tests" ON)
option(POINTMAML_BENCH "Build the benchmarks" ON)
option(POINTMAML_TORCH "Build the LibTorch parts (model, meta, eval, infer, CLI)" ON)
option(POINTMAML_FUZZ "Build the libFuzzer targets (clang only; see fuzz/)" OFF)

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
# The E57 reader's XML section: libxml2 (MIT) rather than Xerces-C (Apache-2.0, a C++ DOM several times larger);
# the section is a few kB, parsed once per file.
find_package(LibXml2 REQUIRED)
find_path(LZF_INCLUDE_DIR lzf.h PATH_SUFFIXES liblzf REQUIRED)
find_library(LZF_LIBRARY lzf REQUIRED)
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
# Local geometry (data/local_geometry): Eigen's closed-form 3×3 symmetric eigensolver, header-only.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

set(PM_WARNINGS -Wall -Wextra -Wpedantic)
if(POINTMAML_WERROR)
  list(APPEND PM_WARNINGS -Werror)
endif()
if(POINTMAML_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Module folders without LibTorch: readers, generator, blocks, episodes, pictures.
set(PM_BASE_MODULES core io synth data viz)
# Module folders that compute with tensors.
set(PM_TORCH_MODULES model meta eval infer)

set(PM_BASE_SOURCES)
foreach(m ${PM_BASE_MODULES})
  file(GLOB _s CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/pointmaml/${m}/*.cpp)
  list(APPEND PM_BASE_SOURCES ${_s})
endforeach()

# The formats module (core/formats_module.h): HDF5 block files and E57's XML section, whose libraries
# take 14 ms to load; the programs load it on first use, so that the other commands start without them.
set(PM_MODULE_SOURCES ${CMAKE_SOURCE_DIR}/src/pointmaml/data/block_store_hdf5.cpp ${CMAKE_SOURCE_DIR}/src/pointmaml/io/e57_xml.cpp)
list(REMOVE_ITEM PM_BASE_SOURCES ${PM_MODULE_SOURCES})

add_library(pointmaml_base STATIC ${PM_BASE_SOURCES})
target_include_directories(pointmaml_base PUBLIC ${CMAKE_SOURCE_DIR}/src ${LZF_INCLUDE_DIR} ${NANOFLANN_INCLUDE_DIR})
target_link_libraries(pointmaml_base PUBLIC fmt::fmt nlohmann_json::nlohmann_json PNG::PNG ZLIB::ZLIB ${LZF_LIBRARY} Threads::Threads ${CMAKE_DL_LIBS})
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/pointmaml/core/formats_module.cpp PROPERTIES
  COMPILE_DEFINITIONS POINTMAML_MODULE_BUILD_DIR="${CMAKE_BINARY_DIR}")
target_link_libraries(pointmaml_base PRIVATE Eigen3::Eigen)
target_compile_options(pointmaml_base PRIVATE ${PM_WARNINGS})
target_compile_definitions(pointmaml_base PUBLIC POINTMAML_VERSION="${PROJECT_VERSION}")

# The synthetic areas' styles (src/pointmaml/synth/areas.json) compiled into the library as a raw
# string, so that an installed binary needs no source tree; a changed table re-runs CMake.
set(PM_AREAS_JSON ${CMAKE_SOURCE_DIR}/src/pointmaml/synth/areas.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PM_AREAS_JSON})
file(READ ${PM_AREAS_JSON} PM_AREAS_JSON_TEXT)
string(FIND "${PM_AREAS_JSON_TEXT}" ")areas_json\"" _pm_delim)
if(NOT _pm_delim EQUAL -1)
  message(FATAL_ERROR "pointmaml: ${PM_AREAS_JSON} contains )areas_json\", the raw string's delimiter; remove it")
endif()
configure_file(${CMAKE_SOURCE_DIR}/cmake/areas_json.cpp.in ${CMAKE_BINARY_DIR}/generated/areas_json.cpp @ONLY)
target_sources(pointmaml_base PRIVATE ${CMAKE_BINARY_DIR}/generated/areas_json.cpp)

# Built beside the programs (where they look for it first); its copy of pointmaml_base is hidden.
# Fuzz builds link it into the programs instead (libFuzzer's coverage hooks live in the program).
option(POINTMAML_FORMATS_MODULE "HDF5 block files and E57's XML in a module loaded on first use" ON)
if(POINTMAML_FUZZ)
  set(POINTMAML_FORMATS_MODULE OFF)
endif()
if(POINTMAML_FORMATS_MODULE)
set_target_properties(pointmaml_base PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into a shared module
add_library(pointmaml_formats MODULE ${PM_MODULE_SOURCES})
set_target_properties(pointmaml_formats PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                                                   CXX_VISIBILITY_PRESET hidden)
target_include_directories(pointmaml_formats SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(pointmaml_formats PRIVATE pointmaml_base ${HDF5_C_LIBRARIES} LibXml2::LibXml2)
target_link_options(pointmaml_formats PRIVATE -Wl,--exclude-libs,ALL)
target_compile_options(pointmaml_formats PRIVATE ${PM_WARNINGS})
else()
  target_sources(pointmaml_base PRIVATE ${PM_MODULE_SOURCES})
  target_compile_definitions(pointmaml_base PUBLIC POINTMAML_FORMATS_BUILT_IN)
  target_include_directories(pointmaml_base SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(pointmaml_base PUBLIC ${HDF5_C_LIBRARIES} LibXml2::LibXml2)
endif()

if(POINTMAML_TORCH)
  find_package(Torch REQUIRED)
  set(PM_TORCH_SOURCES)
  foreach(m ${PM_TORCH_MODULES})
    file(GLOB _s CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/pointmaml/${m}/*.cpp)
    list(APPEND PM_TORCH_SOURCES ${_s})
  endforeach()
  # The library the CLI and the tests link: everything, on top of the torch-free base.
  add_library(pointmaml STATIC ${PM_TORCH_SOURCES})
  target_link_libraries(pointmaml PUBLIC pointmaml_base ${TORCH_LIBRARIES})
  target_compile_options(pointmaml PRIVATE ${PM_WARNINGS})
  target_precompile_headers(pointmaml PRIVATE <ATen/ATen.h> <torch/csrc/autograd/autograd.h>)

  target_compile_definitions(pointmaml PUBLIC POINTMAML_TORCH_VERSION="${Torch_VERSION}")

  # oneDNN's sgemm (libdnnl-dev; Debian's LibTorch links the same libdnnl) for the fp32 GEMMs.
  find_path(DNNL_INCLUDE_DIR dnnl.h)
  find_library(DNNL_LIBRARY dnnl)
  if(DNNL_INCLUDE_DIR AND DNNL_LIBRARY)
    message(STATUS "pointmaml: fp32 GEMMs through oneDNN (${DNNL_LIBRARY})")
    target_compile_definitions(pointmaml PRIVATE POINTMAML_DNNL)
    target_include_directories(pointmaml SYSTEM PRIVATE ${DNNL_INCLUDE_DIR})
    target_link_libraries(pointmaml PUBLIC ${DNNL_LIBRARY})
  else()
    message(STATUS "pointmaml: no oneDNN headers (libdnnl-dev): fp32 GEMMs through at::mm")
  endif()

  # The tasks of a meta-batch (and a test's episodes) run side by side, each with its own share of
  # LibTorch's OpenMP threads (meta/side_by_side.cpp): that sets libgomp's per-thread count, so
  # libgomp is linked directly.
  # GCC's libgomp, the runtime of Debian's (and PyTorch's) LibTorch; another OpenMP runtime beside
  # it would be a second copy, so the tasks then run in turn.
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND AND OpenMP_gomp_LIBRARY)
    set_source_files_properties(${CMAKE_SOURCE_DIR}/src/pointmaml/meta/side_by_side.cpp PROPERTIES COMPILE_DEFINITIONS
                                POINTMAML_OPENMP)
    target_link_libraries(pointmaml PUBLIC ${OpenMP_gomp_LIBRARY})
  endif()

  # Distributed meta-training on c10d: LibTorch ships the Gloo process group, libgloo-dev its headers.
  find_path(GLOO_INCLUDE_DIR gloo/config.h HINTS ${TORCH_INCLUDE_DIRS})
  find_file(PM_C10D_GLOO_HEADER torch/csrc/distributed/c10d/ProcessGroupGloo.hpp HINTS ${TORCH_INCLUDE_DIRS})
  find_library(GLOO_LIBRARY gloo HINTS ${TORCH_INSTALL_PREFIX}/lib)
  set(PM_COLLECTIVE ${CMAKE_SOURCE_DIR}/src/pointmaml/meta/collective.cpp)
  if(GLOO_INCLUDE_DIR AND PM_C10D_GLOO_HEADER)
    message(STATUS "pointmaml: distributed meta-training with c10d Gloo (${GLOO_INCLUDE_DIR})")
    set(_defs POINTMAML_DISTRIBUTED USE_C10D_GLOO)
    find_file(PM_C10D_NCCL_HEADER torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp HINTS ${TORCH_INCLUDE_DIRS})
    find_path(NCCL_INCLUDE_DIR nccl.h)
    if(PM_C10D_NCCL_HEADER AND NCCL_INCLUDE_DIR AND CUDA_FOUND)
      list(APPEND _defs USE_C10D_NCCL)
    endif()
    set_source_files_properties(${PM_COLLECTIVE} PROPERTIES COMPILE_DEFINITIONS "${_defs}" SKIP_PRECOMPILE_HEADERS ON)
    target_include_directories(pointmaml SYSTEM PRIVATE ${GLOO_INCLUDE_DIR})
    if(GLOO_LIBRARY)
      target_link_libraries(pointmaml PUBLIC ${GLOO_LIBRARY})
    endif()
  else()
    message(STATUS "pointmaml: no Gloo headers (libgloo-dev): distributed meta-training disabled")
  endif()
endif()

# The command files are glue (flags, files, calls into the libraries, which do the computing):
# -O1 builds them in half the time of -O3 with no measurable difference at run time, and
# `make demo` waits for them.
set(PM_GLUE_OPT $<$<CONFIG:Release>:-O1>)

# The CLI: one file per subcommand. Files that include the tensor modules need LibTorch. With
# LibTorch, pointmaml-torch has every command and the torch-free `pointmaml` the data commands,
# handing the tensor ones to pointmaml-torch (cli/tensor_forward.h): data commands start at once.
file(GLOB PM_CLI_ALL CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/pointmaml/cli/*.cpp)
set(PM_CLI_FORWARD ${CMAKE_SOURCE_DIR}/src/pointmaml/cli/tensor_forward.cpp)
list(REMOVE_ITEM PM_CLI_ALL ${PM_CLI_FORWARD})
set(PM_CLI_FREE)
foreach(f ${PM_CLI_ALL})
  file(READ ${f} _content)
  if(NOT _content MATCHES "pointmaml/(model|meta|eval|infer)/")
    list(APPEND PM_CLI_FREE ${f})
  endif()
endforeach()
# The torch-free command files but the two programs' own (main, version) are compiled once, into
# an object library both link: each parses CLI11 and nlohmann/json for seconds, and twice as many
# compiles made `make demo` wait (CLI11 and json precompiled once for them).
set(PM_CLI_OWN ${CMAKE_SOURCE_DIR}/src/pointmaml/cli/main.cpp ${CMAKE_SOURCE_DIR}/src/pointmaml/cli/version.cpp)
set(PM_CLI_SHARED ${PM_CLI_FREE})
list(REMOVE_ITEM PM_CLI_SHARED ${PM_CLI_OWN})
add_library(pointmaml_cli_free OBJECT ${PM_CLI_SHARED})
target_compile_options(pointmaml_cli_free PRIVATE ${PM_WARNINGS} ${PM_GLUE_OPT})
target_compile_definitions(pointmaml_cli_free PRIVATE PM_SOURCE_CONFIGS="${CMAKE_SOURCE_DIR}/configs")
target_link_libraries(pointmaml_cli_free PRIVATE pointmaml_base CLI11::CLI11)
target_precompile_headers(pointmaml_cli_free PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp>)
set(PM_CLI_TORCH ${PM_CLI_ALL})
list(REMOVE_ITEM PM_CLI_TORCH ${PM_CLI_SHARED})
if(POINTMAML_TORCH)
  add_executable(pointmaml_cli ${PM_CLI_TORCH} $<TARGET_OBJECTS:pointmaml_cli_free>)
  set_target_properties(pointmaml_cli PROPERTIES OUTPUT_NAME pointmaml-torch)
  target_compile_options(pointmaml_cli PRIVATE ${PM_WARNINGS} ${PM_GLUE_OPT})
  target_compile_definitions(pointmaml_cli PRIVATE PM_SOURCE_CONFIGS="${CMAKE_SOURCE_DIR}/configs")
  target_link_libraries(pointmaml_cli PRIVATE pointmaml CLI11::CLI11)
  # CLI11, json and fmt too: each command file parses them otherwise (≈ 3 s a file).
  target_precompile_headers(pointmaml_cli PRIVATE <ATen/ATen.h> <CLI/CLI.hpp> <nlohmann/json.hpp> <fmt/format.h>)
  # tcmalloc keeps the large activation buffers instead of returning them to the OS each step.
  find_library(TCMALLOC_LIBRARY NAMES tcmalloc_minimal tcmalloc)
  if(TCMALLOC_LIBRARY AND NOT POINTMAML_SANITIZE)
    target_link_libraries(pointmaml_cli PRIVATE ${TCMALLOC_LIBRARY})
  endif()
  # The tensor commands' names and help, from pointmaml-torch itself (rewritten only when they change).
  set(PM_COMMAND_TABLE ${CMAKE_BINARY_DIR}/generated/tensor_commands.inc)
  add_custom_command(OUTPUT ${PM_COMMAND_TABLE}
    COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:pointmaml_cli> -DOUT=${PM_COMMAND_TABLE}
            -P ${CMAKE_SOURCE_DIR}/cmake/command_table.cmake
    DEPENDS pointmaml_cli ${CMAKE_SOURCE_DIR}/cmake/command_table.cmake
    COMMENT "Listing pointmaml-torch's commands")
  add_executable(pointmaml_main ${PM_CLI_OWN} ${PM_CLI_FORWARD} ${PM_COMMAND_TABLE} $<TARGET_OBJECTS:pointmaml_cli_free>)
  target_include_directories(pointmaml_main PRIVATE ${CMAKE_BINARY_DIR}/generated)
  # What --version says without loading LibTorch: the build's facts.
  set(_dist "")
  if(GLOO_INCLUDE_DIR AND PM_C10D_GLOO_HEADER)
    set(_dist "gloo")
  endif()
  target_compile_definitions(pointmaml_main PRIVATE POINTMAML_FORWARD_TENSOR_COMMANDS
    POINTMAML_BUILD_TORCH_VERSION="${Torch_VERSION}" POINTMAML_BUILD_DISTRIBUTED="${_dist}")
else()
  add_executable(pointmaml_main ${PM_CLI_OWN} $<TARGET_OBJECTS:pointmaml_cli_free>)
endif()
set_target_properties(pointmaml_main PROPERTIES OUTPUT_NAME pointmaml)
target_compile_options(pointmaml_main PRIVATE ${PM_WARNINGS})
target_compile_definitions(pointmaml_main PRIVATE PM_SOURCE_CONFIGS="${CMAKE_SOURCE_DIR}/configs")
target_link_libraries(pointmaml_main PRIVATE pointmaml_base CLI11::CLI11)

if(POINTMAML_TESTS)
  # The developers' real files (../shared/data); tests that need them skip where it is absent.
  set(POINTMAML_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "folder holding data/ with the real test files")
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  set(PM_BASE_TESTS)
  foreach(m ${PM_BASE_MODULES})
    file(GLOB _t CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${m}/*_test.cpp)
    list(APPEND PM_BASE_TESTS ${_t})
  endforeach()
  add_executable(base_tests ${PM_BASE_TESTS} ${CMAKE_SOURCE_DIR}/tests/test_main.cpp)
  target_link_libraries(base_tests PRIVATE pointmaml_base GTest::gtest GTest::gmock)
  # The block store's tests write PointNet's files with HDF5 itself.
  target_include_directories(base_tests SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(base_tests PRIVATE ${HDF5_C_LIBRARIES})
  target_include_directories(base_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(base_tests PRIVATE PM_SHARED_DIR="${POINTMAML_SHARED_DIR}"
    PM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PM_CLI="$<TARGET_FILE:pointmaml_main>")
  add_dependencies(base_tests pointmaml_main)
  gtest_discover_tests(base_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  # The tree's formatting (.clang-format), skipped where clang-format is missing.
  add_test(NAME format COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-format.sh)
  set_tests_properties(format PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  if(POINTMAML_TORCH)
    set(PM_TORCH_TESTS)
    foreach(m ${PM_TORCH_MODULES} cli)
      file(GLOB _t CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${m}/*_test.cpp)
      list(APPEND PM_TORCH_TESTS ${_t})
    endforeach()
    add_executable(torch_tests ${PM_TORCH_TESTS} ${CMAKE_SOURCE_DIR}/tests/test_main.cpp)
    target_link_libraries(torch_tests PRIVATE pointmaml GTest::gtest GTest::gmock)
    add_dependencies(torch_tests pointmaml_main)
    target_include_directories(torch_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(torch_tests PRIVATE PM_SHARED_DIR="${POINTMAML_SHARED_DIR}"
      PM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" PM_CLI="$<TARGET_FILE:pointmaml_main>")
    gtest_discover_tests(torch_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endif()

if(POINTMAML_BENCH AND POINTMAML_TORCH)
  find_package(benchmark REQUIRED)
  file(GLOB PM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*_bench.cpp)
  if(PM_BENCH_SOURCES)
    add_executable(micro_bench ${PM_BENCH_SOURCES})
    target_link_libraries(micro_bench PRIVATE pointmaml benchmark::benchmark_main)
  endif()
endif()

if(POINTMAML_FUZZ)
  add_subdirectory(fuzz)
endif()

# The pages' JavaScript (web/: three.js bundled by esbuild, embedded into pointmaml_base) and their browser tests.
include(cmake/web.cmake)

# import pointmaml (python/): the pybind11 module over pointmaml and pointmaml_base, and its tests.
include(cmake/python.cmake)

# Whatever links pointmaml_base loads the formats module at run time: build it with them.
foreach(_t pointmaml_main pointmaml_cli base_tests torch_tests micro_bench pointmaml_python)
  if(TARGET ${_t} AND TARGET pointmaml_formats)
    add_dependencies(${_t} pointmaml_formats)
  endif()
endforeach()
