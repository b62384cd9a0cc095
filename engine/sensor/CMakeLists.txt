# sensor: FrameSource, Player (pacing, looping) and the real sources: PCD
# sequences, TUM / PCL-TIFF image pairs, KIT bimacs detections, OpenNI2 camera.
# Depends on: core. PCL (io), OpenCV (imgcodecs, imgproc) and nlohmann-json are PRIVATE.
anchoring_add_library(sensor
  SRCS    src/player.cc src/file_names.cc src/pcd_sequence_source.cc src/image_pair_source.cc
          src/detections_source.cc src/openni2_source.cc src/image_codec.cc
  PUBLIC  anchoring::core
  PRIVATE pcl_io pcl_common opencv_core opencv_imgcodecs opencv_imgproc nlohmann_json::nlohmann_json)
target_include_directories(anchoring_sensor SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
