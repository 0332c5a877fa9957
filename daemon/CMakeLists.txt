# The service, as parts with one-way dependencies (docs/architecture.md): each
# part uses only the ones added before it. The `standcal` executable is in
# apps/standcal/.
add_subdirectory(settings)
add_subdirectory(checks)
add_subdirectory(store)
add_subdirectory(control)
add_subdirectory(planning)
add_subdirectory(report)
add_subdirectory(run)
add_subdirectory(hardware)
add_subdirectory(service)
