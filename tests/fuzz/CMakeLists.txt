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
  ${PROJECT_SOURCE_DIR}/adapters/fits/cfitsio_library.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/jpeg_reader.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/png_codec.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/tiff_reader.cpp
  ${PROJECT_SOURCE_DIR}/adapters/fits/pgm_reader.cpp
  ${PROJECT_SOURCE_DIR}/core/image/background.cpp
  ${PROJECT_SOURCE_DIR}/core/image/patch.cpp
  ${PROJECT_SOURCE_DIR}/core/image/centroid.cpp
  ${PROJECT_SOURCE_DIR}/core/image/extract.cpp)
target_compile_definitions(fuzz_image_readers PRIVATE
  STARTRACK_CFITSIO_SONAME="${STARTRACK_CFITSIO_SONAME}")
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

# The readers of configuration, calibration, catalog, pattern database, IERS table and the
# calibration request (issue 13 item 12). Their libraries carry the coverage instrumentation
# (-fsanitize=fuzzer-no-link) in this build; configure with -DSTARTRACK_SANITIZE=ON so all
# of the code runs under ASan + UBSan (the run below does):
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#         -DSTARTRACK_BUILD_FUZZ=ON -DSTARTRACK_SANITIZE=ON -DSTARTRACK_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_readers
#   ctest --test-dir build-fuzz -L fuzz -E fuzz_image_readers
# (Without STARTRACK_SANITIZE no runtime would provide the coverage callbacks to the other
# executables of the build, so the libraries stay uninstrumented and only the harnesses
# guide the fuzzer.)
if(STARTRACK_SANITIZE)
  foreach(lib startrack_config startrack_daemon_config startrack_calib startrack_catalog
              startrack_ident startrack_astro startrack_calibration_manager
              startrack_daemon_service startrack_sim_output)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
else()
  message(WARNING "reader fuzz targets: configure with -DSTARTRACK_SANITIZE=ON for coverage "
                  "instrumentation of the readers and ASan/UBSan on all of their code")
endif()

add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE startrack_calib startrack_catalog startrack_ident
                      startrack_dds startrack_warnings)

set(seeds ${CMAKE_CURRENT_BINARY_DIR}/seeds)
add_test(NAME fuzz_reader_seeds COMMAND make_fuzz_seeds ${PROJECT_SOURCE_DIR} ${seeds})
set_tests_properties(fuzz_reader_seeds PROPERTIES LABELS fuzz FIXTURES_SETUP fuzz_reader_seeds)

add_custom_target(fuzz_readers)
add_dependencies(fuzz_readers make_fuzz_seeds)
# startrack_fuzz_reader(NAME LIBRARIES...): fuzz_NAME from fuzz_NAME.cpp, run by ctest on the
# seeds in seeds/NAME (a copy, so the run's new inputs stay out of the seeds) plus the
# regression inputs of regressions/NAME, for STARTRACK_FUZZ_SECONDS.
function(startrack_fuzz_reader name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} startrack_warnings)
  add_dependencies(fuzz_readers fuzz_${name})
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  file(MAKE_DIRECTORY ${regressions})
  add_test(NAME fuzz_${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh ${seeds}/${name} ${corpus}
                   ${regressions} $<TARGET_FILE:fuzz_${name}>
                   -max_total_time=${STARTRACK_FUZZ_SECONDS} -rss_limit_mb=3072 -max_len=65536
                   -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/crash-${name}-)
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz FIXTURES_REQUIRED fuzz_reader_seeds
                       TIMEOUT 600)
endfunction()

startrack_fuzz_reader(daemon_config startrack_daemon_config startrack_config
                      startrack_sim_output)
target_compile_definitions(fuzz_daemon_config PRIVATE
  STARTRACK_FUZZ_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
startrack_fuzz_reader(calibration_file startrack_calib OpenSSL::Crypto
                      nlohmann_json::nlohmann_json)
startrack_fuzz_reader(catalog_file startrack_catalog OpenSSL::Crypto)
startrack_fuzz_reader(pattern_database startrack_ident OpenSSL::Crypto)
startrack_fuzz_reader(iers_table startrack_astro)
startrack_fuzz_reader(calibration_request startrack_daemon_service startrack_calibration_manager
                      startrack_dds)
