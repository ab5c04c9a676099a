# needle_common: what every stage shares (JSON input, HDF5 output, provenance, logging).
configure_file(provenance/CodeVersion.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/common/provenance/CodeVersion.hpp @ONLY)

add_library(needle_common STATIC
  json/JsonInput.cpp
  hdf5/H5File.cpp
  io/AtomicOutput.cpp
  provenance/Sha256.cpp
  provenance/Provenance.cpp
  log/Log.cpp)
target_include_directories(needle_common PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(needle_common SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(needle_common PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog
                      ${HDF5_C_LIBRARIES} OpenSSL::Crypto)
target_compile_definitions(needle_common PUBLIC ${HDF5_DEFINITIONS})
