# The Debian package built from this tree and installed into a fresh root
# (package_test.sh). Not in sanitized or fuzz trees: their binaries are not
# what a package ships.
if(NOT STANDCAL_SANITIZE AND NOT STANDCAL_FUZZ)
  add_test(NAME "package: the Debian package installs into a fresh root: files, user, directories, units; removal keeps the data"
           COMMAND ${CMAKE_CURRENT_LIST_DIR}/package/package_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
  set_tests_properties("package: the Debian package installs into a fresh root: files, user, directories, units; removal keeps the data"
                       PROPERTIES LABELS long TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
