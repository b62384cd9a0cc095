# perception tests: synthetic organized clouds built in the tests, and the
# real clouds in ../shared/data (skipped, saying so, when it is absent).
anchoring_add_test(perception_tracker_test SRCS tracker_test.cc DEPS anchoring::perception LABEL unit)
anchoring_add_test(perception_dnn_classifier_test SRCS dnn_classifier_test.cc DEPS anchoring::perception LABEL unit)
anchoring_add_test(perception_builtin_classifier_test SRCS builtin_classifier_test.cc DEPS anchoring::perception LABEL unit)
add_library(perception_synthetic_table STATIC synthetic_table.cc)
target_link_libraries(perception_synthetic_table PUBLIC anchoring::core)
anchoring_add_test(perception_segmenter_test SRCS segmenter_test.cc
                   DEPS anchoring::perception perception_synthetic_table pcl_common pcl_segmentation LABEL unit)
target_include_directories(perception_segmenter_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
anchoring_add_test(perception_description_test SRCS description_test.cc
                   DEPS anchoring::perception perception_synthetic_table LABEL unit)
anchoring_add_test(perception_real_clouds_test SRCS real_clouds_test.cc
                   DEPS anchoring::perception anchoring::sensor pcl_common pcl_io LABEL unit)
target_include_directories(perception_real_clouds_test SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
anchoring_add_test(perception_perceiver_test SRCS perceiver_test.cc
                   DEPS anchoring::perception perception_synthetic_table LABEL unit)
