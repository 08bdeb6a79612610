# Extra build types: -DCMAKE_BUILD_TYPE=Asan (AddressSanitizer + UndefinedBehaviorSanitizer)
# and -DCMAKE_BUILD_TYPE=Tsan (ThreadSanitizer, for the threaded services).
# -g1: line tables only, all a sanitizer report needs (file:line of every frame); full debug
# information of the Eigen and Fast DDS templates only costs compile and link time and disk.
set(CMAKE_CXX_FLAGS_ASAN "-O1 -g1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all"
    CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_TSAN "-O1 -g1 -fsanitize=thread" CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)
# -DCMAKE_BUILD_TYPE=Fuzz with clang (CC=clang-14 CXX=clang++-14): libFuzzer coverage plus
# AddressSanitizer + UndefinedBehaviorSanitizer on every target; tests/fuzz adds the libFuzzer
# targets (target quad_fuzzers), which link the libFuzzer driver (-fsanitize=fuzzer).
set(CMAKE_CXX_FLAGS_FUZZ
    "-O1 -g1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all"
    CACHE STRING "" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_FUZZ "-fsanitize=address,undefined" CACHE STRING "" FORCE)
