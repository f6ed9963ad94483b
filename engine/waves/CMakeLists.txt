# basintwin::waves: linear and second-order wave kinematics (docs/waves.md).
basintwin_add_library(basintwin_waves ALIAS waves
  SOURCES dispersion.cpp basin.cpp spectrum.cpp focused_group.cpp wavemaker.cpp
          second_order.cpp kinematics.cpp wave_field.cpp record_components.cpp sincos.cpp
          interrupt.cpp simd_kernels.cpp large_table.cpp
  DEPS Eigen3::Eigen)
# The SIMD kernels of simd_kernels.hpp: xsimd (header-only, Debian libxsimd-dev), compiled for
# AVX2 + FMA in their own file and chosen at run time; without contraction, so that they
# compute what the scalar code computes, bit for bit.
find_path(BASINTWIN_XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(basintwin_waves PRIVATE simd_kernels_avx2.cpp)
  target_include_directories(basintwin_waves SYSTEM PRIVATE ${BASINTWIN_XSIMD_INCLUDE_DIR})
  set_source_files_properties(simd_kernels_avx2.cpp PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")
  set_source_files_properties(simd_kernels.cpp PROPERTIES
    COMPILE_DEFINITIONS BASINTWIN_WAVES_AVX2_KERNELS=1)
endif()

basintwin_add_test(dispersion LABEL unit DEPS basintwin::waves)
basintwin_add_test(sincos LABEL unit DEPS basintwin::waves)
basintwin_add_test(second_order LABEL unit DEPS basintwin::waves)
basintwin_add_test(spectrum LABEL unit DEPS basintwin::waves)
basintwin_add_test(wavemaker LABEL unit DEPS basintwin::waves)
basintwin_add_test(focused_group LABEL unit DEPS basintwin::waves)
basintwin_add_test(wave_field LABEL unit DEPS basintwin::waves)
basintwin_add_test(free_wave_lattice LABEL unit DEPS basintwin::waves)
basintwin_add_test(record_components LABEL unit DEPS basintwin::waves)
