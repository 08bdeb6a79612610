find_package(Threads REQUIRED)
# The topic contract's codes as C++ constants (header only, no middleware).
add_library(quad_contract INTERFACE)
target_include_directories(quad_contract INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(quad_contract INTERFACE quad_control)

add_subdirectory(runtime)
add_subdirectory(dds)
add_subdirectory(experiment)
add_subdirectory(controller)
add_subdirectory(plant)
add_subdirectory(monitor)
add_subdirectory(lab/realtime)
add_subdirectory(lab)
