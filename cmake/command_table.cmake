# Writes OUT: pointmaml-torch's command table ("name<TAB>help" lines) as a C++ string literal.
# Usage: cmake -DPROGRAM=<pointmaml-torch> -DOUT=<file> -P command_table.cmake
execute_process(COMMAND ${PROGRAM} --commands OUTPUT_VARIABLE table RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${PROGRAM} --commands failed (${rc})")
endif()
file(WRITE ${OUT}.new "R\"pmtable(${table})pmtable\"\n")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.new ${OUT})
file(REMOVE ${OUT}.new)
