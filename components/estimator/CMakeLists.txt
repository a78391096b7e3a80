# State estimator (issue 6): linear Kalman filter of the base (IMU + leg kinematics), open-loop object estimates
# from the planner's object models, and the DDS component `estimator`.
alma_add_library(alma_estimator
  SOURCES src/kalman_filter.cpp src/state_estimator.cpp src/object_estimator.cpp
  PUBLIC_LIBS alma_model alma_planner Eigen3::Eigen)

if(ALMA_BUILD_TESTS)
  alma_add_gtest(estimator_filter_test SOURCES test/kalman_filter_test.cpp test/alloc_counter.cpp
    LIBS alma_estimator LABELS estimator)
  alma_add_gtest(estimator_object_test SOURCES test/object_estimator_test.cpp test/alloc_counter.cpp
    LIBS alma_estimator LABELS estimator)
endif()
