# startrack_soname_of(VAR LIBRARY): VAR (a cache entry, so that every directory sees it) =
# the SONAME of the shared library file LIBRARY, read with objdump: the name to dlopen when a
# library is loaded on first use instead of linked (adapters/fits/dynamic_library.hpp).
# Configuring stops when objdump cannot read a SONAME from the file.
function(startrack_soname_of var library)
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${library}
                  OUTPUT_VARIABLE dump RESULT_VARIABLE dump_result)
  string(REGEX MATCH "SONAME[ \t]+([^ \t\n]+)" soname_line "${dump}")
  if(NOT dump_result EQUAL 0 OR NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "cannot read the SONAME of ${library} with objdump")
  endif()
  set(${var} "${CMAKE_MATCH_1}" CACHE INTERNAL "soname of ${library} (dlopen)")
endfunction()
