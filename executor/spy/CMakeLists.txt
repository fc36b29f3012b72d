# parex-spy: the live view of a fleet (a terminal, JSON, or a web page with --web).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html PAREX_WEB_INDEX)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js PAREX_WEB_APP)
configure_file(web_assets.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS web/index.html web/app.js)

# Debian builds cpp-httplib as a library (libcpp-httplib-dev); pkg-config finds it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_executable(parex-spy parex_spy.cpp)
target_include_directories(parex-spy PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(parex-spy PRIVATE parex_bus parex_bt parex_pddl parex_graph parex_cli CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
  PkgConfig::HTTPLIB Threads::Threads parex_warnings)
