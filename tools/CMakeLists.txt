# Command-line tools that are not services. One folder per tool.
add_subdirectory(exo_optimize)
add_subdirectory(exo_experiment)
