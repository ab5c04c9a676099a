# needle_coupling: DEM breakage events -> breakage kernels (library) and needle-extract.
add_library(needle_coupling STATIC
  demfile/DemBreakageLog.cpp
  occupancy/ClassOccupancy.cpp
  fit/RateFit.cpp
  fit/DaughterFit.cpp
  paperfit/PaperRateFit.cpp
  extraction/Extraction.cpp
  histfit/HistogramCsv.cpp
  histfit/DemHistograms.cpp
  histfit/KernelParameters.cpp
  histfit/PbmPrediction.cpp
  histfit/MultinomialLikelihood.cpp
  histfit/FisherScoring.cpp
  histfit/FitErrors.cpp
  histfit/HistogramFit.cpp
  histfit/HistogramKernels.cpp)
# Links needle_pbm for the kernels schema (the writer checks its output with the reader) and, in
# histfit/, for the PBM the histogram fit runs.
target_link_libraries(needle_coupling PUBLIC needle_common needle_pbm Eigen3::Eigen GSL::gsl)

add_executable(needle-extract app/main.cpp app/HistogramsCommand.cpp)
target_link_libraries(needle-extract PRIVATE needle_coupling CLI11::CLI11)
