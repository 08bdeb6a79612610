# quad_cyclone_reader: another vendor's reader of the topics (docs/testing.md, Test tools). Its
# types are generated at build time by Cyclone DDS's idlc from the project's own idl/ (into this
# directory of the build tree; nothing generated is committed), and it links Cyclone DDS only.
# Built without the sanitizers of the Asan, Tsan and Fuzz build types: it is another vendor's
# program, which they do not check (a sanitizer runtime would report Cyclone's own allocations).
enable_language(C)
foreach(type ASAN TSAN FUZZ)
  set(CMAKE_EXE_LINKER_FLAGS_${type} "")
endforeach()
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET quad_cyclone_idl FILES ${QUAD_IDL_PATHS})
add_executable(quad_cyclone_reader quad_cyclone_reader.c)
target_compile_options(quad_cyclone_reader PRIVATE -Wall -Wextra -Werror)
target_link_libraries(quad_cyclone_reader PRIVATE quad_cyclone_idl CycloneDDS::ddsc m)
