# Compile options for quadflow's own targets (not for consumers): warnings, and the
# sanitizer build of the asan preset.
# (-Wnull-dereference is left out: with g++ 12 it reports false positives inside libstdc++
# containers at -O2.)
add_library(quadflow_build_options INTERFACE)
target_compile_options(quadflow_build_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  -Wmisleading-indentation -Wduplicated-cond -Wlogical-op)
if(QF_NATIVE)
  target_compile_options(quadflow_build_options INTERFACE -march=native)
endif()
if(QF_SANITIZE)
  target_compile_options(quadflow_build_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(quadflow_build_options INTERFACE -fsanitize=address,undefined)
endif()
