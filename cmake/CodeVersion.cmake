# Writes `git describe` of the source tree into the code-version header (TEMPLATE → OUTPUT), so
# that every output names the code that wrote it. Run as `cmake -P` at every build
# (common/CMakeLists.txt): taken at configure time only, it named the commit of the last
# configure, not of the build. configure_file rewrites the header only when the version
# changed, so an unchanged tree recompiles nothing.
# Inputs: SOURCE_DIR, TEMPLATE, OUTPUT, GIT_EXECUTABLE (empty: no git).
set(NEEDLE_CODE_VERSION "unknown (no git)")
if(GIT_EXECUTABLE)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${SOURCE_DIR}
                  OUTPUT_VARIABLE _describe OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE _rc ERROR_QUIET)
  if(_rc EQUAL 0 AND _describe)
    set(NEEDLE_CODE_VERSION "${_describe}")
  endif()
endif()
configure_file(${TEMPLATE} ${OUTPUT} @ONLY)
