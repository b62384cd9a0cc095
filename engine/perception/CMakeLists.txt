# perception: turns one organized RGB-D frame into percepts (paper §3.1):
# segmentation of the table and the objects on it (normals, plane, clusters,
# refinement), per-cluster description (centroid, boxes, crop, colour
# histogram), and the stock-PCL baseline the benchmark compares against.
# Depends on: core. PCL and OpenCV are PRIVATE: no PCL or OpenCV type appears
# in a public header.
anchoring_add_library(perception
  SRCS    src/organized_cloud.cc src/refiner.cc src/segmenter.cc src/description.cc src/baseline.cc
          src/tracker.cc src/labels.cc src/dnn_classifier.cc src/baseline_tracker.cc src/detections.cc
          src/builtin_classifier.cc src/perceiver.cc
  PUBLIC  anchoring::core
  PRIVATE pcl_common pcl_features pcl_segmentation pcl_filters
          pcl_tracking pcl_search pcl_octree OpenMP::OpenMP_CXX
          opencv_core opencv_imgproc opencv_dnn nlohmann_json::nlohmann_json)
target_include_directories(anchoring_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
