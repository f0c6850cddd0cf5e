add_subdirectory(dynamics)
add_subdirectory(experiments)
