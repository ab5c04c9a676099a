# Records `git describe` at configure time so that every output can name the code that wrote it.
find_package(Git QUIET)
set(NEEDLE_CODE_VERSION "unknown (no git)")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                  OUTPUT_VARIABLE _describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _rc ERROR_QUIET)
  if(_rc EQUAL 0 AND _describe)
    set(NEEDLE_CODE_VERSION "${_describe}")
  endif()
endif()
message(STATUS "needlebreak code version: ${NEEDLE_CODE_VERSION}")
