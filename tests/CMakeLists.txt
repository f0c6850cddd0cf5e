add_subdirectory(dynamics)
add_subdirectory(ocp)
add_subdirectory(experiments)
add_subdirectory(learning)
