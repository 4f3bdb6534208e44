# Finds every dependency; when one is missing, stops with the Debian package that provides it.
include_guard(GLOBAL)

macro(smlc_find_package name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "smlc: dependency '${name}' not found. Install the Debian package '${debian_package}' "
      "(apt-get install ${debian_package}), or run scripts/setup.sh, which installs all of them.")
  endif()
endmacro()

smlc_find_package(Eigen3 libeigen3-dev 3.4 NO_MODULE)
smlc_find_package(CLI11 libcli11-dev CONFIG)
smlc_find_package(tomlplusplus libtomlplusplus-dev CONFIG)
smlc_find_package(nlohmann_json nlohmann-json3-dev 3.10 CONFIG)
smlc_find_package(spectra libspectra-dev CONFIG)
smlc_find_package(PkgConfig pkg-config)
pkg_check_modules(MATIO QUIET IMPORTED_TARGET matio)
if(NOT MATIO_FOUND)
  message(FATAL_ERROR
    "smlc: dependency 'matio' not found. Install the Debian package 'libmatio-dev' "
    "(apt-get install libmatio-dev), or run scripts/setup.sh.")
endif()
if(SMLC_BUILD_TESTS)
  smlc_find_package(GTest libgtest-dev CONFIG)
endif()
if(SMLC_BUILD_BENCH)
  smlc_find_package(benchmark libbenchmark-dev CONFIG)
endif()
