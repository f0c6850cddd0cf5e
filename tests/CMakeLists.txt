add_subdirectory(dynamics)
