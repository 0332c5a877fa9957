# The Debian package (docs/daemon.md, "Installing"): `scripts/package.sh`, or
# `cpack -G DEB` in a build directory, writes standcal_<version>_<arch>.deb.
# It holds what `cmake --install` installs, under /usr: the binaries, both
# units, the sysusers.d and tmpfiles.d entries, the examples and the docs, and
# /etc/standcal/standcal.yaml as a conffile (dpkg keeps a locally edited one on
# upgrade). The maintainer scripts (packaging/debian/) create the user and the
# directories and leave the service disabled; removal and purge keep
# /var/lib/standcal. Runtime dependencies come from dpkg-shlibdeps.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME standcal)
set(CPACK_PACKAGE_VENDOR "standcal developers")
set(CPACK_PACKAGE_CONTACT "standcal developers <standcal@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "guaranteed-accuracy calibration of accelerometer blocks on a two-axis test stand")
set(CPACK_PACKAGE_DESCRIPTION
    "standcal drives a two-axis turntable to the positions of an optimal calibration plan, reads the
block's accelerometers, checks and averages each position and estimates stand errors, sign-dependent
scale factors, misalignments and biases, each with a guaranteed worst-case bound. It runs as a systemd
service (standcal.service, or standcal@BENCH.service for several benches) and ships a simulated stand
and block (standsim).")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)  # the prefix CPack installs to when CPACK_SET_DESTDIR is on
# Absolute destinations (/etc/standcal) are staged under DESTDIR, and the units'
# ExecStart is written for CPACK_PACKAGING_INSTALL_PREFIX (top-level CMakeLists).
set(CPACK_SET_DESTDIR ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: the postinst's fallback where systemd-sysusers is absent.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_LIST_DIR}/../packaging/debian/postinst
    ${CMAKE_CURRENT_LIST_DIR}/../packaging/debian/prerm
    ${CMAKE_CURRENT_LIST_DIR}/../packaging/debian/postrm
    ${CMAKE_CURRENT_LIST_DIR}/../packaging/debian/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
