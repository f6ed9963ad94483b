# basintwin::analysis: harmonic separation, spectra, decay and comparison (docs/analysis.md).
basintwin_add_library(basintwin_analysis ALIAS analysis
  SOURCES fft.cpp spectral.cpp separation.cpp decomposition.cpp metrics.cpp decay.cpp
          resample.cpp
  DEPS Eigen3::Eigen basintwin::io Threads::Threads)

basintwin_add_test(fft LABEL unit DEPS basintwin::analysis)
basintwin_add_test(spectral LABEL unit DEPS basintwin::analysis)
basintwin_add_test(separation LABEL unit DEPS basintwin::analysis)
basintwin_add_test(decomposition LABEL unit DEPS basintwin::analysis)
basintwin_add_test(metrics LABEL unit DEPS basintwin::analysis)
basintwin_add_test(decay LABEL unit DEPS basintwin::analysis)
basintwin_add_test(resample LABEL unit DEPS basintwin::analysis)
