# One find_package / pkg-config call per dependency. Every one of them is a Debian 12 package,
# installed by scripts/setup.sh.
find_package(PkgConfig REQUIRED)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)              # libeigen3-dev
find_package(Ceres REQUIRED)                             # libceres-dev
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)  # libopencv-*-dev
find_package(CycloneDDS REQUIRED)                        # cyclonedds-dev
find_package(yaml-cpp REQUIRED)                          # libyaml-cpp-dev
find_package(spdlog REQUIRED)                            # libspdlog-dev
find_package(CLI11 REQUIRED)                             # libcli11-dev
find_package(nlohmann_json 3 REQUIRED)                   # nlohmann-json3-dev
find_package(GTest REQUIRED)                             # libgtest-dev, libgmock-dev
find_package(benchmark REQUIRED)                         # libbenchmark-dev
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)                           # libssl-dev: MD5 and SHA-256 checksums

pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)              # liberfa-dev
pkg_check_modules(CFITSIO REQUIRED IMPORTED_TARGET cfitsio)        # libcfitsio-dev
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)      # libaravis-dev, libusb-1.0-0-dev
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)     # libsystemd-dev
pkg_check_modules(LIBYAML REQUIRED IMPORTED_TARGET yaml-0.1)      # libyaml-dev: the YAML syntax gate (adapters/config)
