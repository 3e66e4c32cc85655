# `corvidctl dashboard`: the web page and its bridge to the control socket.
# A library of its own so corvidd never links HTTP code.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

set(dashboard_assets
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/dashboard.css
  ${CMAKE_CURRENT_SOURCE_DIR}/assets/dashboard.js)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/assets.cpp "-DFILES=${dashboard_assets}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${dashboard_assets} ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the dashboard's page"
  VERBATIM)

add_library(corvid_dashboard STATIC
  connection_pool.cpp dashboard.cpp daemon_link.cpp listen_address.cpp page_data.cpp request_guard.cpp ${CMAKE_CURRENT_BINARY_DIR}/assets.cpp)
target_include_directories(corvid_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(corvid_dashboard
  PUBLIC corvid_sim nlohmann_json::nlohmann_json CLI11::CLI11
  PRIVATE PkgConfig::CPP_HTTPLIB Threads::Threads corvid_warnings)
