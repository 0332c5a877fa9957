# The executables built from the parts (docs/architecture.md).
add_subdirectory(standcal)
