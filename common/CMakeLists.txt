# Libraries with no middleware in them. Each folder is one target; math/model/control/sim depend
# on Eigen alone, config adds protobuf (the typed configuration schema), stats and impair are plain
# C++.
add_subdirectory(math)
add_subdirectory(model)
add_subdirectory(control)
add_subdirectory(sim)
add_subdirectory(config)
add_subdirectory(runlog)
add_subdirectory(stats)
add_subdirectory(impair)
