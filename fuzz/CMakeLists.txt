# libFuzzer targets, one per parser of untrusted bytes (docs/RELIABILITY.md). Each feeds the
# fuzzer's bytes to one parser; an mvp::Error is the expected answer to bad input, anything
# else (a crash, a sanitizer report, another exception, a leak, a timeout) is a finding.
# Needs Clang with libFuzzer (Debian 12: clang-14 and libclang-rt-14-dev). scripts/fuzz.sh
# configures build-fuzz/ with them and runs every target on its seed corpus in fuzz/corpus/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MVP_BUILD_FUZZERS needs Clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
if(NOT TARGET mvp::io)
  message(FATAL_ERROR "the fuzz targets need nlohmann_json (Debian: nlohmann-json3-dev)")
endif()
set(_mvp_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                    -fno-omit-frame-pointer)
foreach(_name calib npy coco_rle mask_table image_header)
  add_executable(fuzz_${_name} fuzz_${_name}.cpp)
  target_link_libraries(fuzz_${_name} PRIVATE mvp::io)
  target_compile_options(fuzz_${_name} PRIVATE ${_mvp_fuzz_flags})
  target_link_options(fuzz_${_name} PRIVATE ${_mvp_fuzz_flags})
  mvp_target_warnings(fuzz_${_name})
endforeach()
# The mask table parser is the tool's (tools/mvp/app/mask_table.cpp), compiled in directly.
target_sources(fuzz_mask_table PRIVATE ${PROJECT_SOURCE_DIR}/tools/mvp/app/mask_table.cpp)
target_include_directories(fuzz_mask_table PRIVATE ${PROJECT_SOURCE_DIR}/tools/mvp)
