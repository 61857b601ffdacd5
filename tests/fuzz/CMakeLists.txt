# libFuzzer targets (STARTRACK_BUILD_FUZZ=ON with CMAKE_CXX_COMPILER=clang++), wired from
# tests/CMakeLists.txt. The code under test is compiled into the fuzzer itself so
# that it carries libFuzzer's coverage instrumentation. ctest label `fuzz` (never `unit`):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#         -DSTARTRACK_BUILD_FUZZ=ON -DSTARTRACK_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_image_readers make_fuzz_corpus
#   ctest --test-dir build-fuzz -L fuzz
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "STARTRACK_BUILD_FUZZ needs clang++ (libFuzzer); fuzz targets skipped")
  return()
endif()

set(STARTRACK_FUZZ_SECONDS 60 CACHE STRING "Bounded run time of each fuzz test, seconds")

# make_fuzz_corpus: writes the seed corpus of valid image files.
add_executable(make_fuzz_corpus make_fuzz_corpus.cpp)
target_link_libraries(make_fuzz_corpus PRIVATE startrack_fits startrack_warnings)

# fuzz_image_readers: every image reader of adapters/fits on fuzzed bytes.
add_executable(fuzz_image_readers
  fuzz_image_readers.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/image_io.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/fits_reader.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/cfitsio_library.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/libtiff_library.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/jpeg_reader.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/png_codec.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/tiff_reader.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/pgm_reader.cpp
  ${PROJECT_SOURCE_DIR}/core/image/background.cpp
  ${PROJECT_SOURCE_DIR}/core/image/patch.cpp
  ${PROJECT_SOURCE_DIR}/core/image/centroid.cpp
  ${PROJECT_SOURCE_DIR}/core/image/extract.cpp)
target_compile_definitions(fuzz_image_readers PRIVATE
  STARTRACK_CFITSIO_SONAME="${STARTRACK_CFITSIO_SONAME}"
  STARTRACK_LIBTIFF_SONAME="${STARTRACK_LIBTIFF_SONAME}")
target_compile_options(fuzz_image_readers PRIVATE -fsanitize=fuzzer,address,undefined
                       -fno-sanitize-recover=all)
target_link_options(fuzz_image_readers PRIVATE -fsanitize=fuzzer,address,undefined)
find_package(JPEG REQUIRED)
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
target_link_libraries(fuzz_image_readers PRIVATE JPEG::JPEG PNG::PNG TIFF::TIFF ${CMAKE_DL_LIBS}
                      opencv_core Eigen3::Eigen startrack_warnings)

set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_image_readers)
add_test(NAME fuzz_image_readers_corpus COMMAND make_fuzz_corpus ${corpus})
set_tests_properties(fuzz_image_readers_corpus PROPERTIES LABELS fuzz
                     FIXTURES_SETUP fuzz_image_corpus)
# Bounded: -max_total_time seconds.
add_test(NAME fuzz_image_readers
         COMMAND fuzz_image_readers -max_total_time=${STARTRACK_FUZZ_SECONDS} -rss_limit_mb=3072
                 -max_len=65536 ${corpus})
set_tests_properties(fuzz_image_readers PROPERTIES LABELS fuzz
                     FIXTURES_REQUIRED fuzz_image_corpus
                     TIMEOUT 600)
