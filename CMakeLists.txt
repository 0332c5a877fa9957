cmake_minimum_required(VERSION 3.25)
project(standcal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# A dropped Result/Status is an error: every failure is handled or passed on
# (standcal/common/result.hpp).
add_compile_options(-Wall -Wextra -Werror=unused-result)

# Sanitizers / fuzzing (docs/reliability.md). Both instrument every target, so
# they are set before the components are added. Use separate build dirs.
option(STANDCAL_SANITIZE "Build everything with AddressSanitizer + UBSan" OFF)
option(STANDCAL_FUZZ "Build the libFuzzer targets in fuzz/ (clang++ only)" OFF)
# The benchmarks (bench/) are not tests; the instrumented tree leaves them out.
option(STANDCAL_BENCH "Build the benchmarks in bench/" ON)
if(STANDCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined)
endif()
if(STANDCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "STANDCAL_FUZZ=ON needs clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  # Coverage instrumentation for the libraries; fuzz targets link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined
                      -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/coverage-ignorelist.txt)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
# Text formatting (fmt::format); Debian's spdlog is built on this same libfmt.
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)  # header-only; the control protocol and history JSON
find_package(CLI11 2.1 CONFIG REQUIRED)  # header-only; the `standcal` command line
find_package(Threads REQUIRED)
pkg_check_modules(CLP REQUIRED IMPORTED_TARGET clp)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

set(STANDCAL_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
configure_file(config/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/standcal/version.hpp @ONLY)

add_subdirectory(common)
add_subdirectory(config)
add_subdirectory(calibration)
add_subdirectory(estimator)
add_subdirectory(drivers)
add_subdirectory(sim)
add_subdirectory(daemon)
add_subdirectory(apps)
if(STANDCAL_BENCH)
  add_subdirectory(bench)
endif()

include(CTest)
if(BUILD_TESTING)
  find_package(Catch2 2 REQUIRED)
  add_subdirectory(tests)
endif()
if(STANDCAL_FUZZ)
  add_subdirectory(fuzz)
endif()

# systemd units (ExecStart points at the installed binary), sysusers, tmpfiles,
# and the example configuration as /etc/standcal/standcal.yaml (never
# overwriting an existing one). The units are written at install time, so
# that ExecStart follows the prefix of that install: `cmake --install
# --prefix`, or /usr in the Debian package (cmake/Packaging.cmake).
install(CODE "
  foreach(unit standcal.service standcal@.service)
    file(READ \"${CMAKE_CURRENT_SOURCE_DIR}/systemd/\${unit}\" text)
    string(REPLACE \"/usr/bin/standcal\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/standcal\" text \"\${text}\")
    file(WRITE \"${CMAKE_CURRENT_BINARY_DIR}/installed-units/\${unit}\" \"\${text}\")
  endforeach()
  file(INSTALL DESTINATION \"\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\" TYPE FILE
       FILES \"${CMAKE_CURRENT_BINARY_DIR}/installed-units/standcal.service\"
             \"${CMAKE_CURRENT_BINARY_DIR}/installed-units/standcal@.service\")")
install(FILES systemd/standcal.sysusers DESTINATION lib/sysusers.d RENAME standcal.conf)
install(FILES systemd/standcal.tmpfiles DESTINATION lib/tmpfiles.d RENAME standcal.conf)
install(FILES config/standcal.example.yaml config/demo.yaml config/paper-2022.yaml config/paper-2022-joint.yaml
              config/command-stand.yaml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/standcal/examples)
# The shipped device descriptions, next to the examples that name them.
install(DIRECTORY config/devices DESTINATION ${CMAKE_INSTALL_DATADIR}/standcal/examples)
install(FILES README.md docs/daemon.md docs/protocols.md docs/estimator.md docs/simulator.md docs/calibration.md
        docs/configuration.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(CODE "
  set(dest \"\$ENV{DESTDIR}/etc/standcal/standcal.yaml\")
  if(NOT EXISTS \"\${dest}\")
    file(INSTALL \"${CMAKE_CURRENT_SOURCE_DIR}/config/standcal.example.yaml\" DESTINATION \"/etc/standcal\"
         RENAME standcal.yaml)
  endif()")
include(cmake/Packaging.cmake)
