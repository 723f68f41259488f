# `cmake --install`: the headers, the library (and the CUDA backend's, where built), the
# command line, and a package config so that another project writes
#   find_package(octrace 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE octrace::octrace)
# (examples/cpp/). The library is static: its own dependencies are found again by the config.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(octrace_targets octrace)
if(OCTRACE_HAVE_CUDA)
  list(APPEND octrace_targets octrace_cuda)
endif()
install(TARGETS ${octrace_targets} EXPORT octraceTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/octrace DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(OCTRACE_APPS)
  install(TARGETS octrace_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

set(octrace_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/octrace)
install(EXPORT octraceTargets NAMESPACE octrace:: DESTINATION ${octrace_cmake_dir})
configure_package_config_file(cmake/octraceConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/octraceConfig.cmake
                              INSTALL_DESTINATION ${octrace_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/octraceConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/octraceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/octraceConfigVersion.cmake
        DESTINATION ${octrace_cmake_dir})
# The same names inside the build (add_subdirectory users): octrace::octrace.
add_library(octrace::octrace ALIAS octrace)
