# libFuzzer targets: one executable per fuzz/<name>_fuzz.cpp (run them with fuzz/run.sh).
# Configure with clang and POINTMAML_SANITIZE=ON, torch-free (see fuzz/run.sh for the line).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "POINTMAML_FUZZ needs clang (libFuzzer); got ${CMAKE_CXX_COMPILER_ID}. "
                      "Configure with CC=clang-14 CXX=clang++-14.")
endif()
if(NOT POINTMAML_SANITIZE)
  message(WARNING "POINTMAML_FUZZ without POINTMAML_SANITIZE: memory errors will go unnoticed")
endif()

# The library under test gets coverage instrumentation too, or libFuzzer would see only the
# harness's own few branches.
target_compile_options(pointmaml_base PRIVATE -fsanitize=fuzzer-no-link)

file(GLOB PM_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src ${PM_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pointmaml_base)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${PM_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
