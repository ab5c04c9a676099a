# Finds every dependency with find_package and, when one is missing, stops at
# configure time naming the Debian 12 package that provides it.

# needle_require(<find_package args...> APT <debian package>)
macro(needle_require name)
  cmake_parse_arguments(_NR "" "APT" "" ${ARGN})
  find_package(${name} ${_NR_UNPARSED_ARGUMENTS} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "needlebreak: dependency '${name}' not found. "
      "Install it on Debian 12 with: apt-get install ${_NR_APT}")
  endif()
endmacro()

needle_require(Eigen3 3.4 NO_MODULE APT libeigen3-dev)
needle_require(SUNDIALS 6.4 COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense
               sunmatrixsparse sunlinsolklu APT "libsundials-dev libsuitesparse-dev")
needle_require(HDF5 COMPONENTS C APT libhdf5-dev)
needle_require(GSL 2.7 APT libgsl-dev)
needle_require(nlohmann_json 3.11 APT nlohmann-json3-dev)
needle_require(Catch2 2.13 APT catch2)
if(Catch2_VERSION VERSION_GREATER_EQUAL 3)
  message(FATAL_ERROR "needlebreak: the tests are written for Catch2 v2 (Debian 12: apt-get install catch2)")
endif()
needle_require(CLI11 2.1 APT libcli11-dev)
needle_require(spdlog 1.10 APT libspdlog-dev)
needle_require(OpenSSL APT libssl-dev)   # SHA-256 of inputs for provenance
needle_require(OpenMP APT libomp-dev)
