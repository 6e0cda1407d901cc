add_subdirectory(magcal)
