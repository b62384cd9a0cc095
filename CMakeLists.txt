cmake_minimum_required(VERSION 3.25)
project(anchoring VERSION 0.1.0 LANGUAGES C CXX)  # C: VTK (through PCL) needs MPI::MPI_C

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ANCHORING_BUILD_TESTS "Build unit, API and smoke tests" ON)

# Every third-party dependency is found once, here.
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)  # Beast/Asio are header-only
find_package(PCL 1.13 REQUIRED COMPONENTS common io features segmentation filters search kdtree octree tracking)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)                      # PCL's tracker (the benchmark baseline)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CURL REQUIRED)                        # the ConceptNet client (affordance)

include(cmake/AnchoringHelpers.cmake)

# The data that tests and benchmarks read in place (never copied into the repo).
set(ANCHORING_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real test data (../shared/data); tests that need it skip when it is absent")

add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(clients/cpp)
if(ANCHORING_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
