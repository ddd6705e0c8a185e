pvsim_stage(vision DEPS pvsim_core ${OpenCV_LIBS} INTERNAL_HEADERS lwt_feature.h normal_equations.h simd.h
  vector_kernels.h)
# The vision code picks instruction sets with `#pragma GCC target` and passes GCC vector types
# between always-inline functions, which clang (the fuzz build) accepts only with AVX on: the clang
# build is for the host it runs on (docs/reliability.md), the GCC builds stay portable.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  target_compile_options(pvsim_vision PRIVATE -mavx2 -mfma)
  set_source_files_properties(kernels_avx512.cc PROPERTIES COMPILE_OPTIONS "-mavx512f")
endif()
